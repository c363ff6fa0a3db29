task:
  command:
    lin_vel_x_m_s:
    - -1.0
    - 1.0
    lin_vel_y_m_s:
    - -0.5
    - 0.5
    yaw_rate_rad_s:
    - -1.0
    - 1.0
    standing_share: 0.15
    min_speed: 0.1
    resample_s:
    - 4.0
    - 8.0
    ramp_m_s2: 1.0
    ramp_rad_s2: 2.0
    root_z_m:
    - 0.72
    - 0.79
    hand_offset_m: 0.3
    hand_rotation_rad: 0.6
  pushes:
    speed_m_s: 0.5
    interval_s:
    - 5.0
    - 10.0
  rewards:
    lin_vel: 3.0
    yaw_rate: 1.5
    feet_air_time: 1.0
    feet_flight: -1.0
    still_feet_air: -0.5
    feet_swing_height: -20.0
    feet_slip: -0.2
    lin_vel_z: -2.0
    ang_vel_xy: -0.05
    orientation: -2.0
    root_height: -10.0
    upper_body: -0.1
    hip_splay: -0.2
    stand_still: -0.2
    joint_vel: -0.001
    action_rate: -0.01
    torque: -1.0e-05
    joint_limit: -5.0
    undesired_contacts: -1.0
    gait_contact: 0.0
    alive: 2.0
    termination: -200.0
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
    imu_history: 25
    noise: true
    gait_clock_period_s: 1.0
  gait:
    stance_share: 0.6
  episode_length_s: 20.0
  loco_expert: true
  held_joints: []
algo:
  num_steps_per_env: 24
  save_interval: 25
  check_for_nan: true
  logger: tensorboard
  obs_groups:
    actor:
    - proprio
    - command_ee
    - gait_clock
    critic:
    - proprio
    - command_ee
    - privileged
    - gait_clock
  actor:
    class_name: MLPModel
    hidden_dims:
    - 512
    - 256
    - 128
    activation: elu
    obs_normalization: true
    distribution_cfg:
      class_name: GaussianDistribution
      init_std: 0.2
      std_type: scalar
  critic:
    class_name: MLPModel
    hidden_dims:
    - 512
    - 256
    - 128
    activation: elu
    obs_normalization: true
  algorithm:
    class_name: ceer_rl.walk_expert:ExpertImitationPPO
    num_learning_epochs: 5
    num_mini_batches: 4
    clip_param: 0.2
    gamma: 0.99
    lam: 0.95
    value_loss_coef: 1.0
    entropy_coef: 0.0
    learning_rate: 5.0e-05
    max_grad_norm: 1.0
    schedule: adaptive
    desired_kl: 0.01
    imitation: false
    imitation_coef: 1.0
    ppo_imitation_coef: 0.0
env:
  num_envs: 256
  sim_threads: 0
seed: 0
max_iterations: 400
run_name: seed0
resume: true
run_dir: runs/walker/seed0
resume_from: null
init_from: expert:holosoma_g1_loco
torch_threads: 1
learner_threads: 0
symmetry: false
schedule:
- start: 0
  set:
    algo:
      algorithm:
        imitation: true
        learning_rate: 0.0005
ship:
  average_saves: 4
  every: 25
stage:
  name: walker
  task: CEER/G1Walk-v0
ablation:
  name: ours
  teacher: checkpoints/teacher/model.pt
