# @package _global_
# Left-right mirrored copies of every minibatch in PPO (rsl-rl's symmetry augmentation): not yet measured
# against the shipped recipe.
symmetry: true
run_name: symmetry
