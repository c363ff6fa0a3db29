# @package _global_
# experiment=root_target with the root target re-placed at the pelvis for 1 s after each pelvis
# kick (task.motion.root_kick_release_s), so that a kick's displacement is never a lag to walk back
# and only the clip's own travel is asked for. The first of the two redesigns of the travelling
# teacher in docs/experiments/2026-12-18-root-lag-termination.md ("Findings so far"): to be
# measured from scratch against root_target's save 3600 (its crouch, its held-out falls). Not shipped.
defaults:
  - root_target
  - _self_

task:
  motion: {root_kick_release_s: 1.0}
run_name: root_kick_release
