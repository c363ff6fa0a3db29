# @package _global_
# The shipped teacher taught to travel with its clips by slowing them first: experiment=root_target's
# inputs, rewards and root_lag termination, fine-tuned from checkpoints/teacher/model.pt (widened to
# the root inputs, which start at zero weight) at a fixed 1e-5, the clips played at a quarter, half,
# three quarters and then all of their recorded speed (task.motion.playback_rate; the legs step as
# slowly as the root travels). A converged in-place gait asked for full speed at once did not start
# to travel (docs/experiments/2026-12-18-root-lag-termination.md, ft_lag); a slow walk is a small
# step from it. Being measured; not shipped.
defaults:
  - root_target
  - _self_

init_from: checkpoints/teacher/model.pt
max_iterations: 1600
algo: {algorithm: {learning_rate: 1.0e-5, schedule: fixed}}
schedule:
  - {start: 0, set: {task: {motion: {playback_rate: 0.25}}}}
  - {start: 400, set: {task: {motion: {playback_rate: 0.5}}}}
  - {start: 800, set: {task: {motion: {playback_rate: 0.75}}}}
  - {start: 1200, set: {}}   # as recorded, to the end
run_name: travel_curriculum
