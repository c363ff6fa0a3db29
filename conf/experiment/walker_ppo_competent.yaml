# @package _global_
# The shipped walker (stage=walker: 400 iterations imitating holosoma's expert) continued by PPO on
# the walking task's rewards over the held-out locomotion clips' speeds (vx to -1.6 m/s backwards and
# 1.2 forwards, turning to 1.6 rad/s), imitating the expert only where it walks the command
# (imitate_within: it runs -0.32 m/s at any backward command past -0.5 and 0.55 at 1.0), and there
# ten times harder than the kept loss that halved the turning rate
# (docs/experiments/2026-12-25-walker-ppo-imitation.md): PPO free beyond the expert, the expert's
# gait and turn held within. Being measured; not shipped: `ceer-train experiment=walker_ppo_competent`.
defaults:
  - override /stage: walker

resume_from: checkpoints/walker/model.pt
max_iterations: 700
run_name: ppo_competent-seed${seed}
algo:
  algorithm:
    ppo_imitation_coef: 10.0
    imitate_within: {lin_vel_x_m_s: [-0.25, 0.5], lin_vel_y_m_s: [-0.3, 0.3], yaw_rate_rad_s: [-0.95, 0.95]}
task:
  command: {lin_vel_x_m_s: [-1.6, 1.2], lin_vel_y_m_s: [-0.5, 0.5], yaw_rate_rad_s: [-1.6, 1.6],
            ramp_m_s2: 1.0, ramp_rad_s2: 2.0}
schedule:
  - start: 0     # stage=walker's imitation phase, in the expert's ranges
    set:
      algo: {algorithm: {imitation: true, learning_rate: 5.0e-4}}
      task: {command: {lin_vel_x_m_s: [-1.0, 1.0], yaw_rate_rad_s: [-1.0, 1.0]}}
  - start: 400   # PPO (adaptive from the algo's 5e-5), imitating within the box, over the clips' speeds
    set:
      algo: {algorithm: {imitation: false}}
