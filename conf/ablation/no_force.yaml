# @package _global_
# Paper Table I "No-force RL": the same pipeline without external force disturbances, teacher
# and student. Its teacher is `ceer-train stage=teacher ablation=no_force` (the teacher's recipe
# with the forces off, into runs/teacher/no_force); the student starts from that run's latest save.
ablation:
  name: no_force
  teacher: runs/teacher/no_force
task:
  forces:
    enabled: false
