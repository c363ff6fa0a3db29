# @package _global_
# Training without the foot and hand deviation terminations: measured in
# docs/experiments/2026-12-17-no-tracking-terminations.md (39 against 36 of 540 held-out falls, a tie); not shipped.
task:
  terminations:
    tracking_error: false
run_name: no_tracking_terminations
