# @package _global_
# The student's policy does not read f_p's estimate of the spring force and of the impedance
# target's velocity: it reads the teacher's mean there, as if no force acted. f_p cannot sense the
# force from proprioception before the push has moved the robot, and the shipped student fed its
# estimate falls more (eval_tasks, 192 pushed episodes: 40 falls on its estimates, 31 with both held
# at the mean; docs/experiments/2026-12-18-student-unsensed-force.md). Being measured; not shipped.
algo:
  actor:
    unsensed_terms: [external_force, impedance_vel]
run_name: unsensed_force-seed${seed}
