# @package _global_
# The teacher's recipe from scratch with the root target: the reference pelvis's velocity and the
# root target (the clip's pelvis placed where the episode started, on a leash) as inputs, rewards
# for following it, and (root_lag) the episode ends when the pelvis lags it by 0.5 m or 0.6 rad, so
# that the teacher travels and turns with its clips (docs/experiments/2026-12-17-root-target.md,
# 2026-12-18-root-lag-termination.md). Being measured; not shipped. The run in progress
# (runs/teacher/root_lag) had root_lag off for its first 3600 iterations (resumed from
# runs/teacher/root_target's save 3600); once shipped, the teacher's schedule says so.
task:
  observations: {ref_root: true}
  rewards: {root_pos: 1.0, root_yaw: 0.5, root_lin_vel: 1.0, root_yaw_rate: 0.5}
  terminations: {root_lag: true}
  motion: {bin_failures: [anchor_height, anchor_orientation, root_lag]}   # from 9251 (earlier phases: every termination)
run_name: root_lag
