# ceer-train: the default is what `make train` runs.
# The stage comes after the groups it selects (its own task and algo options); an ablation and
# an experiment come last and hold only their deltas. `task` is typed: its fields and defaults
# are the task's settings dataclass (ceer_envs/tasks/track_cfg.py, ceer_envs/tasks/stand.py).
defaults:
  - task: g1_ee_root
  - algo: ppo_student
  - _self_
  - stage: student
  - ablation: ours
  - experiment: null

env:
  num_envs: 256
  sim_threads: 0      # physics threads, 0: every core
seed: 0
max_iterations: 300
run_name: default
# resume from the latest checkpoint in the run folder (same command after a kill)
resume: true
run_dir: runs/${stage.name}/${run_name}
# a checkpoint file to continue from when run_dir holds none (e.g. checkpoints/teacher/model.pt)
resume_from: null
# a checkpoint whose networks and env state start an empty run_dir at iteration 0 (stage=student: the teacher)
init_from: null
torch_threads: 1    # torch threads while collecting rollouts (policy inference on small batches)
learner_threads: 0  # torch threads for PPO's update, 0: every core
symmetry: false     # true: PPO also learns from the left-right mirror of every sample
# Settings that change along training: phases [{start: ITERATION, set: {...}}], each with the
# settings in which iterations start.. (until the next phase) differ from the ones above, e.g.
# {start: 0, set: {algo: {algorithm: {learning_rate: 1e-3}}}}. A phase may set task.* and
# algo.algorithm.{learning_rate,schedule,entropy_coef,imitation}; average_saves: {first: IT, every: N}
# starts a phase from the mean of the run's saves first, first+N, ..., start-1.
schedule: []
# ceer_rl.ship: the shipped file is the mean of the last `saves` saves, `every` iterations apart
ship:
  average_saves: 1
  every: 50

hydra:
  run:
    dir: ${run_dir}
  sweep:
    dir: runs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  output_subdir: .hydra
