# rsl-rl-lib 5.5 runner config of the conventional student (ablation=no_fq, paper Table I "Ours
# w/o f_q"): one MLP on proprio and the EE-root command, no estimators. Stage 1 distils the
# teacher into it with rsl-rl's Distillation (the ablation's schedule switches the algorithm);
# these are stage 2's values (PPO fine-tuning, as the CEER student's), whose critic starts as the
# teacher's.
defaults:
  - ppo_teacher
  - _self_

obs_groups:
  actor: [proprio, command_ee]
  critic: [ref_joints, proprio, privileged]
  student: [proprio, command_ee]            # Distillation's sets (stage 1)
  teacher: [ref_joints, proprio, privileged]
student: ${.actor}                          # the same network that PPO then fine-tunes
teacher: ${.actor}                          # the shipped teacher's actor
algorithm:
  learning_rate: 1.0e-5
