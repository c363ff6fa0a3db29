# @package _global_
# The teacher's recipe from scratch with the root target: the reference pelvis's velocity and the
# root target (the clip's pelvis placed where the episode started, on a leash) as inputs, and
# rewards for following it, so that the teacher travels and turns with its clips
# (docs/experiments/2026-12-17-root-target.md). Being measured; not shipped.
task:
  observations: {ref_root: true}
  rewards: {root_pos: 1.0, root_yaw: 0.5, root_lin_vel: 1.0, root_yaw_rate: 0.5}
run_name: root_target
