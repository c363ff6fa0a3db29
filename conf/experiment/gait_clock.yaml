# @package _global_
# The walker with a gait clock (ceer_envs.mdp.gait) and its swing pattern built into the actor
# (ceer_rl.gait_prior): the policy reads the clock's (sin, cos); while the command travels its
# mean action is the clock's swing pattern (0.8-s cycles, each foot down for 60% of its cycle)
# with a stride at the commanded velocity plus what the MLP adds, and it is paid for feet that
# keep the clock's contact schedule and legs near the pattern. On the rewards alone, without the
# pattern in the actor, it stood for 755 iterations and did not step
# (docs/experiments/2026-12-24-gait-clock.md). It acts on its legs alone and the MLP's part of the
# hip, knee and ankle pitches is bounded while it travels (docs/experiments/2026-12-25-walker-legs-only.md,
# 2026-12-25-walker-stride.md). From scratch (the actor's input changes);
# being trained (checkpoints/in_progress/walker), not yet the stage's default. It selects stage=walker.
defaults:
  - override /stage: walker

task:
  observations: {gait_clock_period_s: 0.8}
  rewards: {gait_contact: 1.0, gait_leg_pattern: 0.5}
  # The pattern carries the commanded velocity: each stance foot sweeps under the hip as far as the
  # pelvis travels while it stands (and turns as it turns), the swing brings it forward again. In
  # place, the walker marched for 2,350 iterations without following a command.
  gait: {stride_leg_length_m: 0.6}
  # The command moves to each new draw at 1 m/s^2 and 2 rad/s^2 and every episode starts still, so the
  # stride grows from a step in place: at once, the bounded strided walker fell within 2 s of most draws.
  command: {ramp_m_s2: 1.0, ramp_rad_s2: 2.0}
  # It acts on its 12 leg joints; the waist and arms stay at the default pose (their actions are
  # dropped by the env and their mean is 0 in the actor, so the gate's student env holds them too).
  # With all 29 in play the prior's run never met a command in 2,525 iterations.
  held_joints: [waist_yaw_joint, waist_roll_joint, waist_pitch_joint,
                left_shoulder_pitch_joint, left_shoulder_roll_joint, left_shoulder_yaw_joint, left_elbow_joint,
                left_wrist_roll_joint, left_wrist_pitch_joint, left_wrist_yaw_joint,
                right_shoulder_pitch_joint, right_shoulder_roll_joint, right_shoulder_yaw_joint, right_elbow_joint,
                right_wrist_roll_joint, right_wrist_pitch_joint, right_wrist_yaw_joint]
algo:
  obs_groups:
    actor: [proprio, command_ee, gait_clock]
    critic: [proprio, command_ee, privileged, gait_clock]
  actor:
    class_name: ceer_rl.gait_prior:GaitPriorActor
    # While the command travels the MLP adds at most 0.3 rad to either knee and 0.2 rad to the hip
    # and ankle pitches (b tanh(x / b)): half the pattern's 0.6-rad knee lift at the swing's peak, and
    # less than its hip and ankle offsets there (0.3) and the stride's at 1 m/s (0.41), so it shapes the
    # step but cannot cancel it. Unbounded, the legs-only walker had cancelled it by iteration 900;
    # with the knees alone bounded, the strided one stood by 1,000 on hips and ankles
    # (2026-12-25-walker-legs-only.md, 2026-12-25-walker-stride.md).
    gait_prior:
      swing_amplitude_rad: '${task.gait.swing_amplitude_rad}'
      stance_share: '${task.gait.stance_share}'
      residual_bound_rad: {left_hip_pitch_joint: 0.2, left_knee_joint: 0.3, left_ankle_pitch_joint: 0.2,
                           right_hip_pitch_joint: 0.2, right_knee_joint: 0.3, right_ankle_pitch_joint: 0.2}
      stride_leg_length_m: '${task.gait.stride_leg_length_m}'
      period_s: '${task.observations.gait_clock_period_s}'
    held_joints: '${task.held_joints}'
run_name: gait_clock
# The stage's schedule on the task's tracking weights (3, 1.5) from the start: the clock's rewards
# are what should make travelling pay more than standing.
schedule:
  - start: 0
    set:
      task: {command: {lin_vel_x_m_s: [-0.5, 1.0], yaw_rate_rad_s: [-1.0, 1.0]}}
      algo: {algorithm: {entropy_coef: 0.005}}
  - start: 1500
    set:
      task: {command: {lin_vel_x_m_s: [-1.0, 1.2]}}
      algo: {algorithm: {entropy_coef: 0.005}}
  - start: 2500
    set:
      task: {command: {lin_vel_x_m_s: [-1.0, 1.2]}}
  - start: 3500
    set: {}
