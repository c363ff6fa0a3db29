# @package _global_
# The student's stage 2 (PPO from iteration 1500) at 1e-4 instead of 1e-5: under the default
# pushes the student falls in a third of its unseen episodes at the end of stage 1 and stage 2 at
# 1e-5 barely moves it. Stage 1 keeps its 3e-4 (its schedule phase). Being measured against
# `make train`'s run at equal iterations, branched from its save 1500 (the end of stage 1).
algo:
  algorithm: {learning_rate: 1.0e-4}
run_name: stage2_lr-seed${seed}
