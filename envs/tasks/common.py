"""Pieces that several tasks share."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ceer_envs import mirror as mir
from ceer_envs.mdp import observations as obs
from ceer_envs.terms import ObsTerm


def proprio_group(joint_pos_history: int = 3, action_history: int = 2) -> dict[str, ObsTerm]:
    """``proprio`` (o_t of the paper): projected gravity, root angular velocity, joint
    positions over the last K steps, the last L actions; what the real robot measures."""
    return {
        "projected_gravity": ObsTerm(obs.projected_gravity, noise_std=0.05, mirror=mir.vectors),
        "root_ang_vel_b": ObsTerm(obs.root_ang_vel_b, noise_std=0.2, scale=0.25, mirror=mir.pseudovectors),
        "joint_pos_rel": ObsTerm(obs.joint_pos_rel, noise_std=0.01, history=joint_pos_history, mirror=mir.joints),
        "last_action": ObsTerm(obs.last_action, history=action_history, mirror=mir.joints),
    }


def _check_range(where: str, value, low_min: float = 0.0) -> tuple[float, float]:
    lo, hi = (float(v) for v in _pair(where, value))
    if not low_min <= lo <= hi:
        raise ValueError(f"{where}: {[lo, hi]}; expected a range [low, high] with {low_min:g} <= low <= high")
    return lo, hi


def _pair(where: str, value) -> tuple:
    value = tuple(value)
    if len(value) != 2:
        raise ValueError(f"{where}: {list(value)}; expected two numbers [low, high]")
    return value


@dataclass
class PushCfg:
    """Pelvis kicks: a horizontal velocity change of up to ``speed_m_s`` every U(interval_s) s."""

    speed_m_s: float = 0.5
    """0: no kicks."""
    interval_s: tuple[float, float] = (4.0, 8.0)

    def __post_init__(self) -> None:
        self.interval_s = _check_range("task.pushes.interval_s", self.interval_s)
        if self.interval_s[0] <= 0:
            raise ValueError(f"task.pushes.interval_s: {list(self.interval_s)}; expected positive seconds")
        if self.speed_m_s < 0:
            raise ValueError(f"task.pushes.speed_m_s: {self.speed_m_s}; expected >= 0")


@dataclass
class ObservationsCfg:
    joint_pos_history: int = 3
    """Steps of joint positions in ``proprio``."""
    action_history: int = 2
    """Past actions in ``proprio``."""
    noise: bool = True
    """Each term's Gaussian noise (off for evaluation)."""

    def __post_init__(self) -> None:
        for name in ("joint_pos_history", "action_history"):
            if getattr(self, name) < 1:
                raise ValueError(f"task.observations.{name}: {getattr(self, name)}; expected at least 1")


class RewardWeights:
    """Base of a task's reward settings: every ``float`` field is the weight of the reward term of
    that name (other fields are the terms' parameters)."""

    def weights(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self) if f.type in ("float", float)}
