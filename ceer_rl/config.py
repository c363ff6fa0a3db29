"""From a composed Hydra config to the env and the rsl-rl runner config.

A run's config has ``stage.task`` (the task id), ``task`` (its typed settings, a dataclass of
``ceer_envs``), ``env`` (worlds and threads), ``algo`` (rsl-rl's runner config, passed through)
and ``schedule`` (:mod:`ceer_rl.schedule`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

import ceer_conf  # noqa: F401 (registers the typed task configs with Hydra)
from ceer_envs.registry import make_task_cfg, task_settings
from ceer_envs.vector_env import CeerVectorEnv


def to_dict(cfg: DictConfig | dict) -> dict[str, Any]:
    return OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)


def task_of(cfg: DictConfig) -> Any:
    """The typed task settings of ``cfg`` (``cfg.task`` for the task ``cfg.stage.task``)."""
    return task_settings(cfg.stage.task, to_dict(cfg.task), where="task")


def make_env(cfg: DictConfig, num_envs: int | None = None, seed: int | None = None,
             task: Any = None) -> CeerVectorEnv:
    """The vector env of ``cfg.stage.task`` with the settings ``task`` (default: ``cfg.task``)."""
    task = task_of(cfg) if task is None else task
    return CeerVectorEnv(
        make_task_cfg(cfg.stage.task, task),
        num_envs=int(num_envs or cfg.env.num_envs),
        nthread=int(cfg.env.get("sim_threads", 0)),
        seed=int(cfg.seed if seed is None else seed),
        return_final_obs=False,
    )


def load_run_config(path: Path) -> DictConfig:
    """A run's resolved ``config.yaml``, checked against the typed task settings of its stage."""
    cfg = OmegaConf.load(path)
    if "task_kwargs" in cfg.get("env", {}):
        raise ValueError(f"{path}: env.task_kwargs is the layout from before the typed task configs; "
                         "recompose it with `ceer-train stage=... --cfg job` and the run's overrides")
    for key in ("stage", "task", "env", "algo"):
        if key not in cfg:
            raise ValueError(f"{path}: no '{key}' section (a config.yaml written by ceer-train is needed)")
    try:
        task_settings(cfg.stage.task, to_dict(cfg.task), where=f"{path}: task")
    except (TypeError, ValueError, KeyError) as exc:
        raise ValueError(str(exc)) from None
    return cfg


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
