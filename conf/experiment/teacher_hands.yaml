# @package _global_
# The shipped teacher's recipe continued for 250 iterations paying the hands what the student's
# stage 2 pays them (ee_impedance 3.0 against 1.0, ee_rot 1.0 against 0) at a fixed 2e-5 (the
# recipe's last phase otherwise): the student inherits its hands from the teacher, which tracks the
# unseen clips at 0.042 m without pushes where the student's line is 0.040. A continuation of the
# shipped file (its iteration 17250, its optimiser), so that, if it wins, it is the recipe's next
# phase. Being measured; not shipped.
resume_from: checkpoints/teacher/model.pt
max_iterations: 17501
ship: {average_saves: 5}   # the mean of the saves 17300, 17350, ..., 17500
algo: {algorithm: {learning_rate: 2.0e-5, schedule: fixed}}
task:
  rewards: {ee_impedance: 3.0, ee_rot: 1.0}
run_name: teacher_hands
