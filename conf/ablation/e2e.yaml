# @package _global_
# Paper Table I "End-to-end RL" (after SkillBlender): an EE-root policy trained from scratch by
# PPO on task rewards alone, with no motion imitation: the hands' pose against the command's
# (ee_impedance, ee_rot), the root's travel and turning against the command's (root_lin_vel,
# root_yaw_rate, root_pos, root_yaw) and the regularisers. The reference clips only make the
# commands; every whole-body imitation term (task_cfg IMITATION_REWARDS) weighs 0.
defaults:
  - override /algo: ppo_e2e
ablation:
  name: e2e
  teacher: null           # from scratch
  student_iterations: 750   # Table I's shorter, stated budget
schedule: []
task:
  observations: {ref_root: true}
  terminations: {tracking_error: false}
  rewards:
    ee_impedance: 2.0
    ee_rot: 1.0
    root_lin_vel: 1.0
    root_yaw_rate: 0.5
    root_pos: 1.0
    root_yaw: 0.5
    body_pos: 0.0
    body_rot: 0.0
    body_lin_vel: 0.0
    body_ang_vel: 0.0
    anchor_pos: 0.0
    anchor_rot: 0.0
    joint_pos: 0.0
    foot_contact: 0.0
    torso_support: 0.0
