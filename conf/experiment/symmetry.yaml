# @package _global_
# Left-right mirrored copies of every minibatch (docs/experiments: not part of any shipped recipe).
symmetry: true
