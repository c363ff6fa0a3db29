# @package _global_
# The shipped teacher taught to travel with its clips: its body targets anchored at the root target
# (task.motion.anchor_at_root_target) instead of its own pelvis, so that a lag behind the clip is an
# error of every body's and both hands' targets, not only of the root terms (the pelvis-anchored
# targets are met by stepping in place). From checkpoints/teacher/model.pt (widened to
# experiment=root_target's root inputs) at a fixed 2e-5, the root target's leash grows
# 0.1 -> 0.2 -> 0.3 m while the clips speed up 0.5 -> 0.75 -> 1 (task.motion.playback_rate), then
# to 0.6 m from 1200: a robot that lags by the whole leash scores the same on every position term
# whether it walks at half the clip's speed or nearly all of it. No root_lag: the lag cannot pass
# the leash. Being measured (docs/experiments/2026-12-21-travel-anchor.md); not shipped.
defaults:
  - root_target
  - _self_

init_from: checkpoints/teacher/model.pt
max_iterations: 1800
algo: {algorithm: {learning_rate: 2.0e-5, schedule: fixed}}
task:
  motion:
    anchor_at_root_target: true
    root_leash_m: 0.6
    root_leash_rad: 0.6
    bin_failures: [anchor_height, anchor_orientation]
  terminations: {root_lag: false}
schedule:
  - {start: 0, set: {task: {motion: {root_leash_m: 0.1, root_leash_rad: 0.15, playback_rate: 0.5}}}}
  - {start: 300, set: {task: {motion: {root_leash_m: 0.2, root_leash_rad: 0.3, playback_rate: 0.75}}}}
  - {start: 600, set: {task: {motion: {root_leash_m: 0.3, root_leash_rad: 0.4}}}}   # clips as recorded from here
  - {start: 1200, set: {}}   # leash 0.6 m, 0.6 rad, to the end
run_name: travel_anchor
