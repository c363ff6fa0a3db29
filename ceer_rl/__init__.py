"""ceer_rl: training and the CEER system on top of ``ceer_envs``."""
