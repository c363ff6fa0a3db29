# @package _global_
# Paper Table I "No-force RL": the same pipeline without external force disturbances, teacher
# and student. Its teacher is `ceer-train stage=teacher ablation=no_force`: the shipped teacher
# fine-tuned with the forces off, 1,000 iterations past its recipe's end (17,251) at the recipe's
# last settings, into runs/teacher/no_force; the student starts from that run's latest save and trains on Table I's shorter budget (750
# iterations, PPO from 375).
ablation:
  name: no_force
  teacher: runs/teacher/no_force
  teacher_resume_from: checkpoints/teacher/model.pt
  teacher_iterations: 18251
  student_iterations: 750
  student_stage2_from: 375
task:
  forces:
    enabled: false
