# @package _global_
# Stage "walker": walk and turn on CEER/G1Walk-v0 in the student's format (the actor reads proprio,
# the EE-root command, whose root part is the commanded velocity's arc over 1 s, and the gait clock;
# the critic also reads the privileged state): the gait the tracking teacher does not learn from its
# clips. It learns from holosoma's pretrained G1 locomotion policy (ceer_rl.walk_expert; fetched from
# its pinned wheel, never committed): the expert's actions on its own rollouts (DAgger), its critic
# learning the task's returns meanwhile; shipped as the mean of the last four saves. PPO on the task's
# rewards after it turned the gait into a shuffle within 200 iterations, and every walker trained
# here by PPO from scratch had fallen or stood (docs/experiments/2026-12-25-walker-expert.md,
# 2026-12-24-walker-from-scratch.md to 2026-12-25-walker-stride.md).
defaults:
  - override /task: g1_walk
  - override /algo: ppo_walker

stage:
  name: walker
  task: CEER/G1Walk-v0
init_from: expert:holosoma_g1_loco
run_name: seed${seed}
max_iterations: 400
ship:
  average_saves: 4   # the shipped file: the mean of saves 325, 350, 375 and 399
  every: 25
task:
  loco_expert: true                         # the expert's input, group loco_expert
  observations: {gait_clock_period_s: 1.0}  # the expert's gait period
  # the expert's command ranges (holosoma's metadata: vx, vy and the turning rate in [-1, 1]), reached
  # at 1 m/s^2 and 2 rad/s^2 from a still start
  command: {lin_vel_x_m_s: [-1.0, 1.0], lin_vel_y_m_s: [-0.5, 0.5], yaw_rate_rad_s: [-1.0, 1.0],
            ramp_m_s2: 1.0, ramp_rad_s2: 2.0}
schedule:
  - start: 0     # the expert's actions on the walker's own rollouts (DAgger); the critic learns the returns
    set:
      algo: {algorithm: {imitation: true, learning_rate: 5.0e-4}}
