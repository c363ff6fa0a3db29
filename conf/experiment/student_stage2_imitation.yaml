# @package _global_
# make train's recipe with stage 2 at 5e-5 (not 1e-5) and the imitation loss kept beside PPO at
# 0.2 (algo.algorithm.ppo_imitation_coef), shipped as the mean of its last 4 saves (2850-3000).
# The pelvis kicks fell the shipped student (20 of 96 episodes, kicks only); the teacher survives
# them on a velocity the student cannot sense, so the student has to learn its own answer by PPO.
# As 300 iterations on top of the shipped student, the mean of saves 3100-3250 fell in 7 of 96
# pushed eval_tasks episodes against 23, eps_p 0.0521 against 0.0515 m
# (docs/experiments/2026-12-19-student-kicks.md). Being measured as a whole run; not shipped.
algo:
  algorithm:
    learning_rate: 5.0e-5
    ppo_imitation_coef: 0.2
max_iterations: 3001   # the last save is 3000, so the 4 averaged saves are 2850, 2900, 2950, 3000
ship:
  average_saves: 4
  every: 50
run_name: stage2_imitation-seed${seed}
