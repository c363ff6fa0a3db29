# @package _global_
# The student's hands on a kernel half as wide: ee_impedance = exp(-|x_ee - x_imp|^2 / sigma^2)
# with sigma 0.05 m instead of 0.1 m. At the shipped student's error (about 0.04 m) the 0.1 m kernel
# is nearly flat (0.85 of its peak) and stage 2's PPO barely feels a centimetre; at 0.05 m the slope
# there is 2.5 times steeper. Stage 1 (imitation) is unchanged but for its critic's returns; the run
# being measured starts stage 2 from `make train`'s save 1499 (resume_from). To be measured against
# the shipped student on the scorecard's unseen clips. Not shipped.
task:
  rewards: {ee_impedance_sigma_m: 0.05}
run_name: sharp_hands-seed${seed}
