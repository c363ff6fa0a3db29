# @package _global_
# The student's hands on a kernel half as wide: ee_impedance = exp(-|x_ee - x_imp|^2 / sigma^2)
# with sigma 0.05 m instead of 0.1 m. At the shipped student's error (about 0.04 m) the 0.1 m kernel
# is nearly flat (0.85 of its peak) and stage 2's PPO barely feels a centimetre; at 0.05 m the slope
# there is 2.5 times steeper. Stage 1 (imitation) is unchanged but for its critic's returns; the run
# measured started stage 2 from `make train`'s save 1499 (resume_from). It won on the scorecard's
# unseen clips (docs/experiments/2026-12-21-student-sharp-hands.md): the width becomes the recipe's
# default, and this file goes, when the student retrained with it is shipped.
task:
  rewards: {ee_impedance_sigma_m: 0.05}
run_name: sharp_hands-seed${seed}
