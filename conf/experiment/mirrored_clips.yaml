# @package _global_
# Every clip's left-right mirror image in the library too (twice the motion data): not yet measured
# against the shipped recipe.
task:
  motion:
    mirrored: true
run_name: mirrored_clips
