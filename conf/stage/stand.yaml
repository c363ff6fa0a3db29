# @package _global_
# Stage "stand": CEER/G1Stand-v0 (the foundation task)
defaults:
  - override /task: g1_stand
  - override /algo: ppo

stage:
  name: stand
  task: CEER/G1Stand-v0
