task:
  motion:
    motions: null
    extra_motions:
    - procedural_stoop
    - procedural_more
    split: train
    manifest: null
    skip_categories:
    - Recovery
    mirrored: false
    bin_s: 1.0
    bin_uniform_ratio: 0.1
    bin_group_shares: {}
    bin_failures:
    - anchor_height
    - anchor_orientation
    root_leash_m: 1.0
    root_leash_rad: 0.8
    playback_rate: 1.0
  forces:
    enabled: true
    mode_probs:
    - 0.05
    - 0.15
    - 0.15
    - 0.15
    - 0.5
    threshold_n:
    - 5.0
    - 15.0
    threshold_dist_m: 0.05
    cap_n:
    - 20.0
    - 30.0
    drift_speed_m_s:
    - 0.02
    - 0.15
    on_s:
    - 1.0
    - 4.0
    off_s:
    - 0.5
    - 3.0
    ramp_s: 0.5
    impedance_kp_n_m:
    - 200.0
    - 200.0
    - 400.0
  pushes:
    speed_m_s: 0.5
    interval_s:
    - 4.0
    - 8.0
  rewards:
    ee_impedance: 1.0
    ee_impedance_sigma_m: 0.1
    force_excess: -0.05
    force_excess_points:
    - left_hand
    - right_hand
    torso_support: 4.0
    body_pos: 1.0
    body_rot: 1.0
    body_lin_vel: 1.0
    body_ang_vel: 1.0
    root_lin_vel: 0.0
    root_yaw_rate: 0.0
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
    fall: -500.0
    ee_rot: 0.0
    root_pos: 0.0
    root_yaw: 0.0
  terminations:
    anchor_height_max_m: 0.25
    anchor_orientation_max_gz: 0.8
    tracking_error: true
    foot_height_max_m: 0.25
    ee_deviation_max_m: 0.4
    root_lag: false
    root_lag_max_m: 0.5
    root_lag_max_rad: 0.6
  randomization:
    enabled: true
    friction_scale:
    - 0.5
    - 1.25
    mass_scale:
    - 0.9
    - 1.1
    torso_com_offset_m: 0.03
    torso_body: torso_link
    pd_gain_scale:
    - 0.9
    - 1.1
    joint_offset_rad: 0.01
    action_delay_prob: 0.5
    contact_timeconst_s: null
  observations:
    joint_pos_history: 3
    action_history: 2
    imu_history: 0
    noise: true
    gait_clock_period_s: 0.0
    ref_root: false
  episode_length_s: 10.0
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
env:
  num_envs: 256
  sim_threads: 1
seed: 0
max_iterations: 20001
run_name: tsup4
resume: true
run_dir: runs/teacher/tsup4
resume_from: runs/teacher/tsup2/model_16500.pt
init_from: null
torch_threads: 1
learner_threads: 1
symmetry: false
schedule:
- start: 0
  set:
    algo:
      algorithm:
        learning_rate: 0.001
        schedule: adaptive
        entropy_coef: 0.005
    task:
      motion:
        extra_motions: []
        bin_failures: null
      rewards:
        fall: 0.0
        torso_support: 0.0
        force_excess_points:
        - left_hand
        - right_hand
        - torso
      forces:
        mode_probs:
        - 0.1
        - 0.2
        - 0.2
        - 0.25
        - 0.25
- start: 4901
  set:
    task:
      motion:
        extra_motions: []
        bin_failures: null
      rewards:
        fall: 0.0
        torso_support: 0.0
        force_excess_points:
        - left_hand
        - right_hand
        - torso
      forces:
        mode_probs:
        - 0.1
        - 0.2
        - 0.2
        - 0.25
        - 0.25
- start: 7501
  set:
    task:
      motion:
        extra_motions: []
        bin_failures: null
      rewards:
        fall: 0.0
        torso_support: 0.0
        force_excess_points:
        - left_hand
        - right_hand
        - torso
- start: 9251
  set:
    task:
      motion:
        extra_motions: []
      rewards:
        fall: 0.0
        torso_support: 0.0
        force_excess_points:
        - left_hand
        - right_hand
        - torso
- start: 11201
  set:
    task:
      motion:
        extra_motions:
        - procedural_stoop
      rewards:
        fall: 0.0
        torso_support: 0.0
        force_excess_points:
        - left_hand
        - right_hand
        - torso
- start: 12801
  set:
    task:
      rewards:
        fall: 0.0
        torso_support: 0.0
        force_excess_points:
        - left_hand
        - right_hand
        - torso
- start: 14151
  set:
    task:
      rewards:
        torso_support: 0.0
        force_excess_points:
        - left_hand
        - right_hand
        - torso
- start: 16001
  average_saves:
    first: 15500
    every: 50
  set:
    task:
      rewards:
        torso_support: 2.0
- start: 16501
  set: {}
ship:
  average_saves: 11
  every: 50
stage:
  name: teacher
  task: CEER/G1Track-v0
ablation:
  name: ours
  teacher: checkpoints/teacher/model.pt
