# rsl-rl-lib 5.5 runner config of the teacher: it observes c_T, o_t and o_p (paper III-A)
num_steps_per_env: 24
save_interval: 50
check_for_nan: true
logger: tensorboard
obs_groups:
  actor: [ref_joints, proprio, privileged]
  critic: [ref_joints, proprio, privileged]
actor:
  class_name: MLPModel
  hidden_dims: [256, 256, 128]
  activation: elu
  obs_normalization: true
  distribution_cfg:
    class_name: GaussianDistribution
    init_std: 1.0
    std_type: scalar
critic:
  class_name: MLPModel
  hidden_dims: [256, 256, 128]
  activation: elu
  obs_normalization: true
algorithm:
  class_name: PPO
  num_learning_epochs: 5
  num_mini_batches: 4
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  value_loss_coef: 1.0
  entropy_coef: 0.005
  learning_rate: 1.0e-3
  max_grad_norm: 1.0
  schedule: adaptive
  desired_kl: 0.01
