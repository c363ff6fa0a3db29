# @package _global_
# Stage "walker": walk and turn from scratch on CEER/G1Walk-v0, in the student's format (the
# policy reads proprio and the EE-root command, whose root part is the commanded velocity's arc
# over 1 s; the critic also reads the privileged state). The gait the tracking teacher does not
# learn from its clips (docs/experiments/2026-12-23-leg-feedback.md and the studies before it).
defaults:
  - override /task: g1_walk
  - override /algo: ppo_walker

stage:
  name: walker
  task: CEER/G1Walk-v0
run_name: seed${seed}
max_iterations: 6000

# The commands widen as it learns: the config's ranges (task.command, the task's defaults: vx in
# [-1.6, 1.2] m/s, turning in [-1.2, 1.2] rad/s) are the last phase's. It first learns to stand
# through the kicks on the legged-gym tracking weights (1, 1); from 2,200 the task's (3, 1.5) pay
# travelling enough to risk a step; from 2,850 no entropy bonus (ppo_walker's 0: at 0.005 the
# noise of the arms, which nothing pays, had grown from 0.5 to 0.8 and spun the pelvis at 1.35
# rad/s against 0.6 without noise). docs/experiments/2026-12-24-walker-from-scratch.md.
schedule:
  - start: 0
    set:
      task: {command: {lin_vel_x_m_s: [-0.5, 1.0], yaw_rate_rad_s: [-1.0, 1.0]},
             rewards: {lin_vel: 1.0, yaw_rate: 1.0}}
      algo: {algorithm: {entropy_coef: 0.005}}
  - start: 2000
    set:
      task: {command: {lin_vel_x_m_s: [-1.0, 1.2]}, rewards: {lin_vel: 1.0, yaw_rate: 1.0}}
      algo: {algorithm: {entropy_coef: 0.005}}
  - start: 2200
    set:
      task: {command: {lin_vel_x_m_s: [-1.0, 1.2]}}
      algo: {algorithm: {entropy_coef: 0.005}}
  - start: 2850
    set:
      task: {command: {lin_vel_x_m_s: [-1.0, 1.2]}}
  - start: 3500
    set: {}
