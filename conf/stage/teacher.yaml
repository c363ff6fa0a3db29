# @package _global_
# Stage "teacher": the compliant motion-tracking teacher on CEER/G1Track-v0 (paper III-A/B)
defaults:
  - override /env: g1_track
  - override /reward: track
  - override /algo: ppo_teacher

stage:
  name: teacher
  task: CEER/G1Track-v0
max_iterations: 20000
