# @package _global_
# Every world's contact softness drawn at each reset (task.randomization.contact_timeconst_s: every
# geom's solref time constant, the model's 0.02 s), so that the policy does not learn the fast
# contact transients of one contact model. With stage=student: its accelerometer ties it to them,
# and in the deployment loop at 1 kHz it falls on a clip that the env's 200 Hz plays
# (docs/experiments/2026-12-20-student-accelerometer.md). To be measured against the shipped
# student: that clip at 1 kHz, and the scorecard. Not shipped.
task:
  randomization: {contact_timeconst_s: [0.01, 0.04]}
run_name: contact_softness-seed${seed}
