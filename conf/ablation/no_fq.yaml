# @package _global_
# Paper Table I "Ours w/o f_q": a conventional teacher-student pipeline. The student is one MLP
# on proprio and the EE-root command (no estimators, no teacher layout), distilled from the
# shipped teacher with rsl-rl's Distillation on its own rollouts (DAgger), then fine-tuned by
# PPO like ours, at the same rate, on Table I's shorter budget (750 iterations, PPO from 375).
defaults:
  - override /algo: ppo_no_fq
ablation:
  name: no_fq
  teacher: checkpoints/teacher/model.pt
  student_iterations: 750
  student_stage2_from: 375
schedule:
  - start: 0          # stage 1: behaviour cloning of the teacher's actions (rsl-rl Distillation)
    set:
      algo: {algorithm: {class_name: Distillation, learning_rate: 3.0e-4, gradient_length: 6}}
  - start: ${ablation.student_stage2_from}   # stage 2: PPO fine-tuning at the config's rate
    set: {}
