"""Configuration of a CEER vector env, as data. Tasks build these in factories."""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ceer_envs.terms import ObsTerm, Term, TerminationTerm
from ceer_robots.g1 import G1Options


@dataclass(frozen=True)
class ActionCfg:
    """Actions are joint position offsets around the default pose, in policy units.

    target_j = default_j + scale_j * clip(a_j, -clip, clip) with
    scale_j = scale_factor * effort_limit_j / kp_j (rad per unit action).
    """

    scale_factor: float = 0.25
    clip: float = 100.0
    held_joints: tuple[str, ...] = ()
    """Joints held at the default pose: their actions are replaced by 0 after clipping (so the
    targets, the last action the policy reads and the action-rate penalty all see 0). A walker
    that acts on its legs alone holds the waist and arms (``task.held_joints``)."""


@dataclass(frozen=True)
class IntervalEvent:
    """Call ``func(env, ids, **params)`` on each world every U(interval_range_s) seconds."""

    func: Callable[..., None]
    interval_range_s: tuple[float, float]
    params: Mapping[str, Any] = field(default_factory=dict)


class Component:
    """Per-world state that a task adds to the env (motion references, external forces ...).

    Hooks, called for every world at once: ``reset(env, ids)`` after the state of
    worlds ``ids`` was reset; ``pre_physics(env)`` after the actions became targets and
    before the substeps; ``post_physics(env)`` after the substeps, before terminations,
    rewards and observations; ``log(env)``: scalars for ``info["log"]`` each step. Terms
    reach a component as ``env.components[name]``. ``state_dict()`` / ``load_state_dict(state)``:
    what a training checkpoint keeps of the component (e.g. the adaptive sampling bins), so
    that a resumed run goes on where it stopped.
    """

    def reset(self, env, ids) -> None:  # noqa: B027 (hooks are optional)
        pass

    def pre_physics(self, env) -> None:  # noqa: B027
        pass

    def post_physics(self, env) -> None:  # noqa: B027
        pass

    def log(self, env) -> dict[str, float]:
        return {}

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:  # noqa: B027
        pass


@dataclass(frozen=True)
class EnvCfg:
    observations: Mapping[str, Mapping[str, ObsTerm]]
    """Observation groups (``proprio``, ``command_ee``, ``ref_joints``, ``privileged``) to their terms."""
    rewards: Mapping[str, Term]
    terminations: Mapping[str, TerminationTerm]
    reset: Term
    """Event that samples the initial state of the worlds being reset: func(env, ids, **params)."""
    events: Mapping[str, IntervalEvent] = field(default_factory=dict)
    metrics: Mapping[str, Term] = field(default_factory=dict)
    """Per-step diagnostics ``f(env) -> (N,)``; their mean over the worlds is logged as
    ``Metrics/<name>`` (the term's weight is ignored)."""
    components: Mapping[str, Callable[..., Component]] = field(default_factory=dict)
    """Factories ``f(env) -> Component``, built in order when the env is built."""
    robot: G1Options = field(default_factory=G1Options)
    action: ActionCfg = field(default_factory=ActionCfg)
    decimation: int = 4
    """Physics substeps per policy step: 200 Hz physics, 50 Hz policy."""
    episode_length_s: float = 20.0
    obs_noise: bool = True
    """Add each observation term's noise (off for evaluation)."""
    push_decay: float = 0.9
    """Per-step decay of the logged push velocity (privileged observation)."""
    actor_groups: tuple[str, ...] | None = None
    """The observation groups a policy may read (None: any; the registry sets it per task id)."""


def dataclass_from_dict(cls: type, values: Any, where: str) -> Any:
    """An instance of the dataclass ``cls`` from a (nested) mapping of its fields.

    Nested dataclass fields are built the same way; a key that is not a field is an error
    that names it (``where.key``). Values are passed as they are: the dataclasses check
    their own ranges in ``__post_init__``."""
    if isinstance(values, cls):
        return values
    if values is None:
        return cls()
    if not isinstance(values, Mapping):
        raise TypeError(f"{where}: expected a mapping of {cls.__name__}'s fields, got {type(values).__name__}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = [k for k in values if k not in names]
    if unknown:
        raise ValueError(f"{where}.{unknown[0]}: not a field of {cls.__name__}; expected some of {names}")
    kwargs = {k: dataclass_from_dict(hints[k], v, f"{where}.{k}") if dataclasses.is_dataclass(hints[k]) else v
              for k, v in values.items()}
    return cls(**kwargs)
