# @package _global_
# Stage "walker": walk and turn from scratch on CEER/G1Walk-v0, in the student's format (the
# policy reads proprio and the EE-root command, whose root part is the commanded velocity's arc
# over 1 s; the critic also reads the privileged state). The gait the tracking teacher does not
# learn from its clips (docs/experiments/2026-12-23-leg-feedback.md and the studies before it).
defaults:
  - override /task: g1_walk
  - override /algo: ppo_walker

stage:
  name: walker
  task: CEER/G1Walk-v0
run_name: seed${seed}
max_iterations: 6000
