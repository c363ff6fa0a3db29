# @package _global_
# Stage "teacher": the compliant motion-tracking teacher on CEER/G1Track-v0 (paper III-A/B).
# The task's and algo's values are the shipped teacher's last ones; the schedule gives the
# settings in which the earlier iterations of its recipe differed from them.
defaults:
  - override /task: g1_track
  - override /algo: ppo_teacher

stage:
  name: teacher
  task: CEER/G1Track-v0
run_name: ${ablation.name}   # runs/teacher/ours; ablation=no_force: runs/teacher/no_force (its student's teacher)
# An ablation's teacher may go on from the shipped one (ablation.teacher_resume_from) for more
# iterations (ablation.teacher_iterations), at the recipe's last settings and the ablation's own.
resume_from: ${oc.select:ablation.teacher_resume_from,null}
max_iterations: ${oc.select:ablation.teacher_iterations,17251}
ship:
  average_saves: 11   # the shipped file: the mean of the saves 16750, 16800, ..., 17250
  every: 50

# Each phase: its first iteration and the settings in which it differs from the values above.
schedule:
  - start: 0          # exploration: adaptive learning rate from 1e-3, more entropy; no extra clip
    set:              # folders, every failure feeds the bins, no fall penalty or torso support
      algo: {algorithm: {learning_rate: 1.0e-3, schedule: adaptive, entropy_coef: 0.005}}
      task:
        motion: {extra_motions: [], bin_failures: null}
        rewards: {fall: 0.0, torso_support: 0.0, force_excess_points: [left_hand, right_hand, torso]}
        forces: {mode_probs: [0.1, 0.2, 0.2, 0.25, 0.25]}
  - start: 4901       # fine-tuning at a fixed 5e-6 from here on
    set:
      task:
        motion: {extra_motions: [], bin_failures: null}
        rewards: {fall: 0.0, torso_support: 0.0, force_excess_points: [left_hand, right_hand, torso]}
        forces: {mode_probs: [0.1, 0.2, 0.2, 0.25, 0.25]}
  - start: 7501       # the torso pushed in a third of the episodes (partial mode at 0.5)
    set:
      task:
        motion: {extra_motions: [], bin_failures: null}
        rewards: {fall: 0.0, torso_support: 0.0, force_excess_points: [left_hand, right_hand, torso]}
  - start: 9251       # only falls feed the adaptive bins
    set:
      task:
        motion: {extra_motions: []}
        rewards: {fall: 0.0, torso_support: 0.0, force_excess_points: [left_hand, right_hand, torso]}
  - start: 11201      # deep stoops from the floor
    set:
      task:
        motion: {extra_motions: [procedural_stoop]}
        rewards: {fall: 0.0, torso_support: 0.0, force_excess_points: [left_hand, right_hand, torso]}
  - start: 12801      # more plain procedural clips
    set:
      task:
        rewards: {fall: 0.0, torso_support: 0.0, force_excess_points: [left_hand, right_hand, torso]}
  - start: 14151      # a fall costs 500 more
    set:
      task:
        rewards: {torso_support: 0.0, force_excess_points: [left_hand, right_hand, torso]}
  - start: 16001      # from the mean of the saves 15500-16000: the torso over the feet at weight 2
    average_saves: {first: 15500, every: 50}
    set:
      task:
        rewards: {torso_support: 2.0}
  - start: 16501      # weight 4: the values above, to the end
    set: {}
