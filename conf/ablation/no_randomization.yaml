# @package _global_
# Without domain randomisation and observation noise (for measuring their effect).
task:
  randomization:
    enabled: false
  observations:
    noise: false
run_name: no_randomization
