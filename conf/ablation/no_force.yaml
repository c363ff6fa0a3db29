# @package _global_
# Paper Table I "No-force RL": the same pipeline without external force disturbances.
task:
  forces:
    enabled: false
run_name: no_force
