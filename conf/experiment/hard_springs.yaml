# @package _global_
# Springs and kicks harder than the evaluation's (caps 25-35 N, kicks up to 0.6 m/s): measured as
# `hardpush` (docs/experiments/2026-12-16-fall-penalty-and-harder-springs.md), 34 of 360 held-out falls; not shipped.
task:
  forces:
    cap_n: [25.0, 35.0]
  pushes:
    speed_m_s: 0.6
run_name: hard_springs
