# @package _global_
# Stage "student": the EE-root student (paper III-B) on CEER/G1EERoot-v0, started from the shipped
# teacher (init_from): stage 1 learns the teacher's actions and the estimators on the student's
# own rollouts (DAgger), stage 2 fine-tunes by PPO, keeping the estimator losses. The stage is a
# phase of the schedule, so a resumed run goes on in the stage it was in. Stage 2 pays the hands
# more than the teacher's recipe does (ee_impedance 3.0, ee_rot 1.0 against 1.0 and 0): at the
# teacher's weights PPO makes the hands worse (docs/experiments/2026-12-18-student-stage-2.md).
# Stage 1 keeps the teacher's weights, for its critic's returns. The student reads the pelvis
# accelerometer's last 25 readings (0.5 s, in proprio; the teacher's weights for them start at zero):
# it senses a kick at the step it lands, and f_p's velocity estimate with it is a third better; at
# the same budget the student falls about half as often under the default pushes
# (docs/experiments/2026-12-20-student-accelerometer.md).
defaults:
  - override /task: g1_ee_root
  - override /algo: ppo_student

stage:
  name: student
  task: CEER/G1EERoot-v0
init_from: ${ablation.teacher}   # ablation=ours: checkpoints/teacher/model.pt
run_name: ${ablation.name}-seed${seed}
max_iterations: ${oc.select:ablation.student_iterations,3000}   # Table I's ablations: a shorter, stated budget
ship:
  average_saves: 31   # the shipped file: the mean of stage 2's saves 1500, 1550, ..., 2950 and 2999
  every: 50
task:
  rewards: {ee_impedance: 3.0, ee_rot: 1.0}
  observations: {imu_history: 25}

schedule:
  - start: 0          # stage 1: imitation of the teacher (DAgger) + estimators + the critic's returns
    set:
      algo: {algorithm: {imitation: true, learning_rate: 3.0e-4}}
      task: {rewards: {ee_impedance: 1.0, ee_rot: 0.0}}   # the teacher's weights
  - start: ${oc.select:ablation.student_stage2_from,1500}   # stage 2: PPO fine-tuning + estimators, at the config's rate
    set: {}
