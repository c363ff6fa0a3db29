# @package _global_
# Paper Table I "No-force RL": the same pipeline without external force disturbances.
env:
  task_kwargs:
    forces: false
run_name: no_force
