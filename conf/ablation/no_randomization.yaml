# @package _global_
# Without domain randomisation and observation noise (for measuring their effect).
ablation:
  name: no_randomization
  teacher: checkpoints/teacher/model.pt
task:
  randomization:
    enabled: false
  observations:
    noise: false
