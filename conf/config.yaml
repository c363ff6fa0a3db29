# ceer-train: the default is what `make train` runs.
# The stage comes after the groups it selects (its own env, reward and algo options); an
# ablation comes last and holds only its deltas.
defaults:
  - env: g1_stand
  - reward: stand
  - algo: ppo
  - _self_
  - stage: stand
  - ablation: none

seed: 0
max_iterations: 300
run_name: default
# resume from the latest checkpoint in the run folder (same command after a kill)
resume: true
run_dir: runs/${stage.name}/${run_name}
# a checkpoint file to continue from when run_dir holds none (e.g. checkpoints/teacher/model.pt)
resume_from: null
# with resume_from: multiply the policy's action std by this at the start (< 1: a fine-tuning
# run explores less); applied once, when the run folder is empty, never on a resume of the run
resume_from_std_scale: 1.0
torch_threads: 1    # torch threads while collecting rollouts (policy inference on small batches)
symmetry: false    # true: PPO also learns from the left-right mirror of every sample (ceer_envs/mirror.py)
learner_threads: 0  # torch threads for PPO's update, 0: every core (BENCHMARKS.md: split threads)

hydra:
  run:
    dir: ${run_dir}
  job:
    chdir: false
  output_subdir: .hydra
