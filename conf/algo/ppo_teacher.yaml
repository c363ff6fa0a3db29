# rsl-rl-lib 5.5 runner config of the teacher: it observes c_T, o_t and o_p (paper III-A);
# ppo.yaml's settings apart from these. The shipped teacher's last (fine-tuning) values; the
# stage's schedule sets the earlier ones.
defaults:
  - ppo
  - _self_

save_interval: 50
obs_groups:
  actor: [ref_joints, proprio, privileged]
  critic: [ref_joints, proprio, privileged]
actor:
  hidden_dims: [256, 256, 128]
  distribution_cfg:
    init_std: 1.0
critic:
  hidden_dims: [256, 256, 128]
algorithm:
  entropy_coef: 0.001
  learning_rate: 5.0e-6
  schedule: fixed
