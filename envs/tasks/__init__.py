"""Task factories: each returns an :class:`~ceer_envs.env_cfg.EnvCfg`."""
