"""Task registry: Gymnasium ids to task factories, and the entry points Gymnasium calls."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym

from ceer_envs.env_cfg import EnvCfg
from ceer_envs.tasks.stand import make_stand_cfg
from ceer_envs.tasks.track import make_track_cfg

TASKS: dict[str, Callable[..., EnvCfg]] = {
    "CEER/G1Stand-v0": make_stand_cfg,
    "CEER/G1Track-v0": make_track_cfg,
}
"""Every registered task id and the factory of its config."""

_ENV_KWARGS = ("nthread", "seed", "obs_noise", "return_final_obs")


def make_task_cfg(task_id: str, **task_kwargs: Any) -> EnvCfg:
    if task_id not in TASKS:
        raise KeyError(f"unknown task {task_id!r}; registered: {sorted(TASKS)}")
    return TASKS[task_id](**task_kwargs)


def make_vec_env(task_id: str, num_envs: int = 1, **kwargs: Any):
    """Build the batched vector env of ``task_id``. Keys other than the env's own go to the factory."""
    from ceer_envs.vector_env import CeerVectorEnv

    kwargs.pop("max_episode_steps", None)  # the task config owns the episode length
    env_kwargs = {k: kwargs.pop(k) for k in _ENV_KWARGS if k in kwargs}
    return CeerVectorEnv(make_task_cfg(task_id, **kwargs), num_envs=num_envs, **env_kwargs)


def make_single_env(task_id: str, **kwargs: Any):
    """One world of ``task_id`` as a plain ``gymnasium.Env`` (for Sync/AsyncVectorEnv)."""
    from ceer_envs.single_env import SingleWorldEnv

    return SingleWorldEnv(make_vec_env(task_id, num_envs=1, **kwargs))


def register_all() -> None:
    for task_id in TASKS:
        if task_id in gym.registry:
            continue
        gym.register(
            id=task_id,
            entry_point=f"ceer_envs.registry:_single_{_attr(task_id)}",
            vector_entry_point=f"ceer_envs.registry:_vec_{_attr(task_id)}",
            disable_env_checker=True,
        )


def _attr(task_id: str) -> str:
    return task_id.replace("/", "_").replace("-", "_")


def __getattr__(name: str):
    # entry points per task id, resolved lazily: _vec_CEER_G1Stand_v0, _single_CEER_G1Stand_v0
    for task_id in TASKS:
        if name == f"_vec_{_attr(task_id)}":
            return lambda num_envs=1, **kw: make_vec_env(task_id, num_envs=num_envs, **kw)
        if name == f"_single_{_attr(task_id)}":
            return lambda **kw: make_single_env(task_id, **kw)
    raise AttributeError(name)
