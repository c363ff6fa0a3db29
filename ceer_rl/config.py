"""From a composed Hydra config to the env and the rsl-rl runner config."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from omegaconf import DictConfig, OmegaConf

from ceer_envs.registry import make_task_cfg
from ceer_envs.terms import with_weights
from ceer_envs.vector_env import CeerVectorEnv


def to_dict(cfg: DictConfig | dict) -> dict[str, Any]:
    return OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)


def make_env(cfg: DictConfig, num_envs: int | None = None, seed: int | None = None) -> CeerVectorEnv:
    """The vector env of ``cfg.stage.task`` with ``cfg.env`` settings and ``cfg.reward`` weights."""
    env_cfg = to_dict(cfg.env)
    task_cfg = make_task_cfg(cfg.stage.task, **env_cfg.get("task_kwargs", {}))
    task_cfg = replace(task_cfg, rewards=with_weights(task_cfg.rewards, to_dict(cfg.reward), where="conf/reward"))
    return CeerVectorEnv(
        task_cfg,
        num_envs=int(num_envs or env_cfg["num_envs"]),
        nthread=int(env_cfg.get("sim_threads", 0)),
        seed=int(cfg.seed if seed is None else seed),
        obs_noise=bool(env_cfg.get("obs_noise", True)),
        return_final_obs=False,
    )


MIRROR_AUGMENTATION = "ceer_rl.rsl_adapter:mirror_augmentation"


def runner_cfg(cfg: DictConfig) -> dict[str, Any]:
    """rsl-rl's train config from ``cfg.algo`` (plus the run name and seed)."""
    out = to_dict(cfg.algo)
    out["run_name"] = cfg.run_name
    out["seed"] = int(cfg.seed)
    if cfg.get("symmetry", False):  # left-right mirrored copies of every minibatch (ceer_envs.mirror)
        out["algorithm"]["symmetry_cfg"] = {"use_data_augmentation": True, "use_mirror_loss": False,
                                            "mirror_loss_coeff": 0.0, "data_augmentation_func": MIRROR_AUGMENTATION}
    return out
