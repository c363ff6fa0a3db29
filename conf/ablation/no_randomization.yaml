# @package _global_
# Without domain randomisation and observation noise (for measuring their effect).
env:
  obs_noise: false
  task_kwargs:
    randomize: false
run_name: no_randomization
