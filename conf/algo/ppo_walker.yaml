# rsl-rl-lib 5.5 runner config of the walker (CEER/G1Walk-v0): an asymmetric actor-critic, the
# actor on the student's inputs, the critic also on the privileged state. The exploration noise
# starts at ppo's 0.5: at 0.8 (and entropy 0.01) the 29 joints shook the robot over in under two
# seconds for 170 iterations.
defaults:
  - ppo
  - _self_

obs_groups:
  actor: [proprio, command_ee]
  critic: [proprio, command_ee, privileged]
actor:
  hidden_dims: [512, 256, 128]
critic:
  hidden_dims: [512, 256, 128]
algorithm:
  entropy_coef: 0.0  # the last phase's; stage=walker's schedule pays 0.005 up to iteration 2,850
