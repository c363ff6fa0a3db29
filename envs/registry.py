"""Task registry: Gymnasium ids to task factories, and the entry points Gymnasium calls."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import gymnasium as gym

from ceer_envs.env_cfg import EnvCfg, dataclass_from_dict
from ceer_envs.tasks.stand import StandTaskCfg, make_stand_cfg
from ceer_envs.tasks.track import make_track_cfg
from ceer_envs.tasks.track_cfg import TrackTaskCfg
from ceer_envs.tasks.walk import WalkTaskCfg, make_walk_cfg


@dataclass(frozen=True)
class TaskSpec:
    factory: Callable[[Any], EnvCfg]
    """``factory(settings) -> EnvCfg``."""
    settings: type
    """The task's typed settings (a dataclass; its defaults are the shipped recipe's)."""
    actor_groups: tuple[str, ...] | None = None
    """The observation groups a policy of this task may read (None: any); the other groups are
    for the critic and for training labels. ``gait_clock`` (the time, as a gait clock) is there
    only with ``task.observations.gait_clock_period_s``: a walker's, which the gate runs beside the
    student."""
    summary: str = ""


TASKS: dict[str, TaskSpec] = {
    "CEER/G1Stand-v0": TaskSpec(make_stand_cfg, StandTaskCfg, summary="stand and balance"),
    "CEER/G1Track-v0": TaskSpec(make_track_cfg, TrackTaskCfg,
                                summary="the teacher: track whole-body references under spring forces"),
    "CEER/G1EERoot-v0": TaskSpec(make_track_cfg, TrackTaskCfg, actor_groups=("proprio", "command_ee", "gait_clock"),
                                 summary="the student: the teacher's simulation, references and forces; the "
                                         "policy reads only proprioception and the 16-D EE-root command"),
    "CEER/G1Walk-v0": TaskSpec(make_walk_cfg, WalkTaskCfg, actor_groups=("proprio", "command_ee", "gait_clock"),
                               summary="the walker: walk and turn at sampled velocities given as EE-root "
                                       "commands, from the student's proprioception"),
}
"""Every registered task id, the factory of its env config and its settings class."""

_ENV_KWARGS = ("nthread", "seed", "obs_noise", "return_final_obs")


def task_spec(task_id: str) -> TaskSpec:
    if task_id not in TASKS:
        raise KeyError(f"unknown task {task_id!r}; registered: {sorted(TASKS)}")
    return TASKS[task_id]


def task_settings(task_id: str, task: Any = None, where: str = "task") -> Any:
    """The typed settings of ``task_id`` from ``task``: an instance, a (nested) mapping of the
    fields that differ from the defaults, or None for the defaults."""
    return dataclass_from_dict(task_spec(task_id).settings, task, where)


def make_task_cfg(task_id: str, task: Any = None) -> EnvCfg:
    """The env config of ``task_id`` with settings ``task`` (see :func:`task_settings`)."""
    spec = task_spec(task_id)
    return replace(spec.factory(task_settings(task_id, task)), actor_groups=spec.actor_groups)


def make_vec_env(task_id: str, num_envs: int = 1, task: Any = None, **kwargs: Any):
    """Build the batched vector env of ``task_id``: ``task`` is its settings (instance or mapping);
    the other keys are the env's own (``nthread``, ``seed``, ``obs_noise``, ``return_final_obs``)."""
    from ceer_envs.vector_env import CeerVectorEnv

    kwargs.pop("max_episode_steps", None)  # the task config owns the episode length
    unknown = [k for k in kwargs if k not in _ENV_KWARGS]
    if unknown:
        raise TypeError(f"{task_id}: unknown argument(s) {unknown}; expected task=... or some of {list(_ENV_KWARGS)}")
    return CeerVectorEnv(make_task_cfg(task_id, task), num_envs=num_envs, **kwargs)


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
