# rsl-rl-lib 5.5 runner config of the walker (CEER/G1Walk-v0): an asymmetric actor-critic, the
# actor on the student's inputs, the critic also on the privileged state. The exploration noise
# is ppo's (0.5 to start, entropy 0.005): at 0.8 and 0.01 the 29 joints shook the robot over in
# under two seconds for 170 iterations.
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
