# @package _global_
# The shipped teacher taught to turn with its clips by targets whose heading leads: the body targets'
# anchor turns ahead of the robot's heading by 1 s times the smoothed gap between the reference
# pelvis's turning rate and the robot's (task.motion.anchor_yaw_lead_s), at most 0.4 rad; x, y stay
# on the pelvis, so there is no travel to catch up after a push (the velocity lead's falls,
# docs/experiments/2026-12-21-travel-by-feet-and-lead.md). The lead is an input
# (ref_joints.anchor_lead, zero weights at the start), which a student's f_q can estimate from the
# command's heading change and its gyroscope. From checkpoints/teacher/model.pt at a fixed 2e-5.
# Measured at save 500: it does not turn (0.05 of the clip's 1.48 rad) and 10 of 45 held-out
# episodes fall under the default pushes (the shipped teacher: 2); deleted in the next commit.
init_from: checkpoints/teacher/model.pt
max_iterations: 1000
schedule: []   # the recipe's last settings throughout (its phases count from the shipped run's iteration 0)
algo: {algorithm: {learning_rate: 2.0e-5, schedule: fixed}}
task:
  motion: {anchor_yaw_lead_s: 1.0, anchor_lead_max_rad: 0.4}
run_name: yaw_lead
