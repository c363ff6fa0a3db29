# @package _global_
# The shipped teacher taught to travel by targets that lead: the body targets' anchor sits ahead of
# the robot's pelvis by 0.5 s times the smoothed gap between the reference pelvis's velocity and the
# robot's (task.motion.anchor_lead_s; x, y and heading), clamped at 0.3 m / 0.3 rad, and the lead is
# an input (ref_joints.anchor_lead; zero weights at the start). A robot slower than its clip sees
# every target ahead, as with the deleted travel_anchor, which started the shipped teacher
# travelling within 100 iterations; unlike its root target the lead integrates nothing, so a lag or
# a push leaves no debt to catch up (travel_anchor fell on the held-out human clips, sinking as it
# caught up). From checkpoints/teacher/model.pt at a fixed 2e-5, a 0.2 m / 0.2 rad bound for the
# first 150 iterations. Being measured; not shipped.
init_from: checkpoints/teacher/model.pt
max_iterations: 1000
algo: {algorithm: {learning_rate: 2.0e-5, schedule: fixed}}
task:
  motion: {anchor_lead_s: 0.5, anchor_lead_max_m: 0.3, anchor_lead_max_rad: 0.3}
schedule:
  - {start: 0, set: {task: {motion: {anchor_lead_max_m: 0.2, anchor_lead_max_rad: 0.2}}}}
  - {start: 150, set: {}}
run_name: velocity_lead
