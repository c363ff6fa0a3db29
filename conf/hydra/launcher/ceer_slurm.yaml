# Sweeps on a Slurm cluster: `ceer-train -m hydra/launcher=ceer_slurm stage=student
# ablation=ours,no_fq,no_force,e2e seed=0,1` (hydra-submitit-launcher; its `submitit_slurm` with
# these settings). One job per run: every core of a node's share for the physics (env.sim_threads=0),
# 12 h each. A job that reaches its time limit is requeued (max_num_timeout) and ceer-train
# resumes it from its latest save. Set the partition (and account) of your cluster, e.g.
# `hydra.launcher.partition=cpu`.
defaults:
  - submitit_slurm

timeout_min: 720
cpus_per_task: 16
mem_gb: 32
tasks_per_node: 1
nodes: 1
max_num_timeout: 5
array_parallelism: 8
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
