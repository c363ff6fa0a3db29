# rsl-rl-lib 5.5 runner config of the walker (stage=walker, CEER/G1Walk-v0): an asymmetric
# actor-critic, the actor on the student's inputs and the gait clock, the critic also on the
# privileged state, trained by ceer_rl.walk_expert.ExpertImitationPPO: the schedule's first phase
# imitates the pretrained expert (the frozen teacher init_from loads, on the env's loco_expert
# group; imitation: true) while the critic learns the task's returns. These are PPO's values, for a
# phase after it (the shipped recipe has none: PPO turned the gait into a shuffle).
defaults:
  - ppo
  - _self_

obs_groups:
  actor: [proprio, command_ee, gait_clock]
  critic: [proprio, command_ee, privileged, gait_clock]
actor:
  hidden_dims: [512, 256, 128]
  distribution_cfg:
    init_std: 0.2   # the walker's exploration while it collects the expert's labels (the imitation loss leaves it)
critic:
  hidden_dims: [512, 256, 128]
algorithm:
  class_name: ceer_rl.walk_expert:ExpertImitationPPO
  imitation: false         # PPO on the task's rewards
  imitation_coef: 1.0
  ppo_imitation_coef: 0.0  # weight of the imitation loss in the pass after PPO
  learning_rate: 5.0e-5    # adaptive (ppo's desired_kl 0.01) from here
  entropy_coef: 0.0
