# @package _global_
# Training episodes of at most 20 s: measured as `more3_long` (docs/experiments/2026-12-16-third-seed-and-20s-episodes.md),
# fewer procedural falls but no better overall; not shipped.
task:
  episode_length_s: 20.0
run_name: long_episodes
