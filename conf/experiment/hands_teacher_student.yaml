# @package _global_
# The student's recipe from the teacher continued for the hands (experiment=teacher_hands with
# stage=teacher, shipped to checkpoints/in_progress/teacher_hands): does a teacher 7% better on the
# unseen clips' hands give a student within the hands' line (0.040 m)? Being measured; not shipped.
init_from: checkpoints/in_progress/teacher_hands/model.pt
run_name: hands_teacher-seed${seed}
