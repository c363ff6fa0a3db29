# rsl-rl-lib 5.5 runner config of the walker (CEER/G1Walk-v0): an asymmetric actor-critic, the
# actor on the student's inputs, the critic also on the privileged state.
defaults:
  - ppo
  - _self_

obs_groups:
  actor: [proprio, command_ee]
  critic: [proprio, command_ee, privileged]
actor:
  hidden_dims: [512, 256, 128]
  distribution_cfg:
    init_std: 0.8
critic:
  hidden_dims: [512, 256, 128]
algorithm:
  entropy_coef: 0.01
