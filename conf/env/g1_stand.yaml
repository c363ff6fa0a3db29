num_envs: 256
sim_threads: 0      # 0: all cores
obs_noise: true
task_kwargs:
  push_speed_m_s: 0.5
  push_interval_s: [3.0, 6.0]
  joint_pos_history: 3
  action_history: 2
