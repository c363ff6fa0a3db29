# Sweeps in parallel on one machine: `ceer-train -m hydra/launcher=ceer_joblib ...` runs
# n_jobs runs at a time (hydra-joblib-launcher, in processes). Give each job its share of the
# cores, e.g. 2 jobs on 16 cores: `hydra.launcher.n_jobs=2 env.sim_threads=8`.
defaults:
  - joblib

n_jobs: 2
backend: loky
