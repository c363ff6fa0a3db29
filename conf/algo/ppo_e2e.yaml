# rsl-rl-lib 5.5 runner config of the end-to-end EE-root policy (ablation=e2e): a plain MLP on
# proprio and the EE-root command, from scratch; the critic also sees the privileged state.
defaults:
  - ppo
  - _self_

obs_groups:
  actor: [proprio, command_ee]
  critic: [proprio, command_ee, privileged]
save_interval: 50
actor:
  hidden_dims: [256, 256, 128]   # the teacher's (and the student's policy's) size
critic:
  hidden_dims: [256, 256, 128]
