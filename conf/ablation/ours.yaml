# @package _global_
# Paper Table I "Ours": the full method. The student starts from the shipped teacher.
ablation:
  name: ours
  teacher: checkpoints/teacher/model.pt   # what stage=student starts from (init_from)
