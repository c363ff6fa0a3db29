# @package _global_
# Fixed shares of the episode starts for the box pick-up and the stoop clips: measured in
# docs/experiments/2026-12-16-fixed-shares-and-averaged-saves.md (kept the box pick-up, the rest got worse); not shipped.
task:
  motion:
    bin_group_shares: {omomo: 0.05, procedural_stoop: 0.2}
run_name: box_stoop_shares
