# rsl-rl-lib 5.5 runner config of the CEER student (paper III-B): the actor sees proprio and the
# EE-root command; its estimators f_q, f_p rebuild the teacher's inputs for the teacher's policy
# (ceer_rl/student.py). The critic keeps the teacher's inputs (privileged: training only).
# These are stage 2's values (PPO fine-tuning); the stage's schedule sets stage 1's.
defaults:
  - ppo_teacher
  - _self_

obs_groups:
  actor: [proprio, command_ee]
  critic: [ref_joints, proprio, privileged]
actor:
  class_name: ceer_rl.student:EERootStudent
  estimator_hidden_dims: [512, 256]
  unsensed_terms: []      # estimated terms the policy reads at the teacher's mean, not the estimate
algorithm:
  class_name: ceer_rl.student:StudentPPO
  imitation: false        # stage 2: PPO (+ the estimator losses)
  imitation_coef: 1.0
  ppo_imitation_coef: 0.0  # stage 2: weight of the imitation loss in the pass after PPO
  estimator_coef: 1.0
  learning_rate: 1.0e-5
