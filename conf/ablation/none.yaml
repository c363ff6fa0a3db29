# @package _global_
# No ablation: the full method ("ours" in the paper's Table I).
