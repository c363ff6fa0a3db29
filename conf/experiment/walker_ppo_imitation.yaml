# @package _global_
# The shipped walker (stage=walker: 400 iterations imitating holosoma's expert) continued by PPO on
# the walking task's rewards over the held-out locomotion clips' speeds (vx to -1.6 m/s backwards and
# 1.2 forwards, turning to 1.6 rad/s), the expert's imitation loss kept beside PPO
# (ppo_imitation_coef; the expert reads the command clipped to its own range, so beyond it the label
# is its gait at the limit): PPO alone turned the gait into a shuffle within 200 iterations. Does
# the kept gait reach the backward jog's speed? Being measured; not shipped.
resume_from: checkpoints/walker/model.pt
max_iterations: 700
run_name: ppo_imitation-seed${seed}
algo: {algorithm: {ppo_imitation_coef: 1.0}}
task:
  command: {lin_vel_x_m_s: [-1.6, 1.2], lin_vel_y_m_s: [-0.5, 0.5], yaw_rate_rad_s: [-1.6, 1.6],
            ramp_m_s2: 1.0, ramp_rad_s2: 2.0}
schedule:
  - start: 0     # stage=walker's imitation phase, in the expert's ranges
    set:
      algo: {algorithm: {imitation: true, learning_rate: 5.0e-4}}
      task: {command: {lin_vel_x_m_s: [-1.0, 1.0], yaw_rate_rad_s: [-1.0, 1.0]}}
  - start: 400   # PPO (adaptive from the algo's 5e-5) with the imitation loss, over the clips' speeds
    set:
      algo: {algorithm: {imitation: false}}
