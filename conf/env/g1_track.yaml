num_envs: 256
sim_threads: 0      # 0: all cores
obs_noise: true
task_kwargs:
  motions: null     # null: the clips of motion_data/manifest.yaml with split `split`
  extra_motions: null  # clips/folders added to those, e.g. [procedural_stoop] (`ceer-motions generate --stoops`)
  split: train
  skip_categories: [Recovery]  # manifest categories left out (fall-and-get-up)
  mirrored_clips: false        # true: every clip's left-right mirror image too
  forces: true      # spring forces at the hands and torso (the no_force ablation sets false)
  randomize: true   # domain randomisation
  push_speed_m_s: 0.5
  push_interval_s: [4.0, 8.0]
  joint_pos_history: 3
  action_history: 2
  episode_length_s: 10.0
  terminate_on_tracking_error: true  # end an episode when a hand or foot strays (off in ceer-eval)
  bin_uniform_ratio: 0.1  # share of episodes started in a uniformly drawn bin (the rest follow the bins' failure rates)
  bin_group_shares: null  # fixed shares of the episode starts for clip folders, e.g. {omomo: 0.05}
  force_mode_probs: null  # spring-force modes none/left/right/both/partial per episode (null: 0.1, 0.2, 0.2, 0.25, 0.25)
  force_cfg: null   # other ForceCfg fields for training, e.g. {cap_n: [25, 35]} (evaluation uses the defaults)
  force_excess_points: null  # push points whose spring force beyond 20 N is penalised (null: left_hand, right_hand, torso)
  bin_failures: null  # terminations that count as failures for the adaptive bins (null: all), e.g. [anchor_height, anchor_orientation]
