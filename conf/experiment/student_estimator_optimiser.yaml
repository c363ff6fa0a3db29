# @package _global_
# make train's recipe with the estimators in their own optimiser (Adam at a constant 1e-3, their
# own gradient-norm clip), learning their loss alone in both stages; the policy reads their
# estimates detached, and PPO's optimiser and its rates (3e-4, then 1e-5) hold the policy and the
# critic only. Inside the shipped recipe's shared optimiser f_p estimates the pelvis velocity three
# times worse than an offline fit of its size on the same rollouts
# (docs/experiments/2026-12-20-student-velocity-estimate.md). Being measured as a whole run; not shipped.
algo:
  algorithm:
    estimator_learning_rate: 1.0e-3
run_name: estimator_optimiser-seed${seed}
