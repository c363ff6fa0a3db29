env:
  num_envs: 256
  sim_threads: 1
  obs_noise: true
  task_kwargs:
    motions: null
    extra_motions:
    - procedural_stoop
    - procedural_more
    split: train
    skip_categories:
    - Recovery
    mirrored_clips: false
    forces: true
    randomize: true
    push_speed_m_s: 0.5
    push_interval_s:
    - 4.0
    - 8.0
    joint_pos_history: 3
    action_history: 2
    episode_length_s: 10.0
    terminate_on_tracking_error: true
    bin_uniform_ratio: 0.1
    bin_group_shares: null
    force_mode_probs:
    - 0.05
    - 0.15
    - 0.15
    - 0.15
    - 0.5
    force_cfg: null
    force_excess_points:
    - left_hand
    - right_hand
    bin_failures:
    - anchor_height
    - anchor_orientation
reward:
  ee_impedance: 1.0
  force_excess: -0.05
  torso_support: 4.0
  body_pos: 1.0
  body_rot: 1.0
  body_lin_vel: 1.0
  body_ang_vel: 1.0
  anchor_pos: 0.5
  anchor_rot: 0.5
  joint_pos: 0.5
  foot_contact: 0.2
  foot_slip: -0.2
  action_rate: -0.05
  joint_limit: -5.0
  torque: -1.0e-05
  undesired_contacts: -0.1
  alive: 0.5
  termination: -20.0
  fall: -500
algo:
  num_steps_per_env: 24
  save_interval: 50
  check_for_nan: true
  logger: tensorboard
  obs_groups:
    actor:
    - ref_joints
    - proprio
    - privileged
    critic:
    - ref_joints
    - proprio
    - privileged
  actor:
    class_name: MLPModel
    hidden_dims:
    - 256
    - 256
    - 128
    activation: elu
    obs_normalization: true
    distribution_cfg:
      class_name: GaussianDistribution
      init_std: 1.0
      std_type: scalar
  critic:
    class_name: MLPModel
    hidden_dims:
    - 256
    - 256
    - 128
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
    entropy_coef: 0.001
    learning_rate: 5.0e-06
    max_grad_norm: 1.0
    schedule: fixed
    desired_kl: 0.01
seed: 0
max_iterations: 20001
run_name: tsup4
resume: true
run_dir: runs/teacher/tsup4
resume_from: runs/teacher/tsup2/model_16500.pt
resume_from_std_scale: 1.0
torch_threads: 1
symmetry: false
learner_threads: 1
stage:
  name: teacher
  task: CEER/G1Track-v0
