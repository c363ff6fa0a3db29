# The procedural clip folders `make assets` builds (`ceer-motions generate-all`), each with the
# arguments of `ceer-motions generate` that make it. `procedural` is in the manifest (train and
# held-out clips); procedural_stoop and procedural_more are the teacher recipe's
# task.motion.extra_motions; eval_tasks (standing reaches, wiping, writing, holds with a squat) is
# trained on by nothing: the student is judged on it.
procedural: {minutes: 30, seed: 0}
procedural_stoop: {minutes: 12, seed: 1, stoops: true}
procedural_more: {minutes: 24, seed: 2}
eval_tasks: {minutes: 6, seed: 100, tasks: true, clip_s: 30}
