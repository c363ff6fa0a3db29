# weight of each reward term of CEER/G1Track-v0, by name (unknown names are an error)
ee_impedance: 1.0
force_excess: -0.05
torso_support: 0.0  # torso over the feet as the impedance law says (x_ref + F/Kp relative to the stance)
body_pos: 1.0
body_rot: 1.0
body_lin_vel: 1.0
body_ang_vel: 1.0
anchor_pos: 0.5
anchor_rot: 0.5
joint_pos: 0.5
foot_contact: 0.2
foot_slip: -0.2
action_rate: -0.05
joint_limit: -5.0
torque: -1.0e-5
undesired_contacts: -0.1
alive: 0.5
termination: -20.0
fall: 0.0          # extra penalty when the episode ends by a fall (pelvis height or tilt), on top of termination
