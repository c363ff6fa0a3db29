# @package _global_
# experiment=root_target with a pelvis-height reward on a 5 cm kernel (task.rewards.pelvis_height),
# which the root target's crouch (the pelvis 4-7 cm low, the hips flexed 0.4-0.7 rad past the
# reference's) cannot collect. The second of the two redesigns of the travelling teacher in
# docs/experiments/2026-12-18-root-lag-termination.md ("Findings so far"): to be measured from
# scratch against root_target's save 3600, beside experiment=root_kick_release. Not shipped.
defaults:
  - root_target
  - _self_

task:
  rewards: {pelvis_height: 1.0}
run_name: root_posture
