# @package _global_
# The student (stage=student) rewarded more, in stage 2 (PPO), for what it is judged on: the hands
# against their impedance targets (ee_impedance 1.0 -> 3.0) and their orientation (ee_rot 0.0 ->
# 1.0). Under the teacher's weights stage 2 makes the hands worse (eps_p 0.044 m at 1700, 0.054
# at 2999 on eval_tasks) while the joints and the falls get better. Stage 1 (imitation) keeps the
# teacher's weights, for its critic's returns. Being measured against `make train`'s run at equal
# iterations, branched from its save 1500 (the end of stage 1).
task:
  rewards: {ee_impedance: 3.0, ee_rot: 1.0}
schedule:
  - start: 0
    set:
      algo: {algorithm: {imitation: true, learning_rate: 3.0e-4}}
      task: {rewards: {ee_impedance: 1.0, ee_rot: 0.0}}
  - start: 1500
    set: {}
run_name: ee_weighted-seed${seed}
