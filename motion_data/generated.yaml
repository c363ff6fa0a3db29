# The procedural clip folders `make assets` builds (`ceer-motions generate-all`), each with the
# arguments of `ceer-motions generate` that make it. `procedural` is in the manifest (train and
# held-out clips); the other two are the teacher recipe's task.motion.extra_motions.
procedural: {minutes: 30, seed: 0}
procedural_stoop: {minutes: 12, seed: 1, stoops: true}
procedural_more: {minutes: 24, seed: 2}
