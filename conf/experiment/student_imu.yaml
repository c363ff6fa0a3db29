# @package _global_
# make train's recipe with the pelvis accelerometer in `proprio` (its last 25 readings, 0.5 s, of the
# mean specific force over each 20 ms step, in g; ceer_envs/mdp/imu.py): the policy and both estimators
# read it, the teacher's weights for it start at zero (the teacher's checkpoint widens). The student
# falls to the pelvis kicks, which the teacher survives on its velocity input and f_p estimates
# poorly (docs/experiments/2026-12-19-student-kicks.md, 2026-12-20-student-velocity-estimate.md);
# an accelerometer senses a kick at the step it lands, and half a second of it gives the velocity
# (offline, on the shipped student's training frames under the training's noise, it takes the
# velocity's error from 0.132 to 0.079, where 3 readings reach only 0.110). Being measured; not shipped.
task:
  observations: {imu_history: 25}
run_name: imu25-seed${seed}
