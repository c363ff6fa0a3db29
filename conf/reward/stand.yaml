# weight of each reward term of CEER/G1Stand-v0, by name (unknown names are an error)
alive: 2.0
upright: 1.0
root_height: 1.0
default_pose: 0.5
root_lin_vel_xy: -0.2
root_ang_vel: -0.05
joint_vel: -0.001
action_rate: -0.01
torque: -1.0e-5
joint_limit: -1.0
termination: -50.0
