"""Pieces that several tasks share."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

from ceer_envs import mirror as mir
from ceer_envs.env_cfg import Component
from ceer_envs.mdp import imu
from ceer_envs.mdp import observations as obs
from ceer_envs.terms import ObsTerm

STANDARD_GRAVITY_M_S2 = 9.81
"""The accelerometer term's unit (its scale is 1 / this: at rest it reads 1 upwards)."""


def proprio_group(ob: ObservationsCfg) -> dict[str, ObsTerm]:
    """``proprio`` (o_t of the paper): projected gravity, root angular velocity, joint
    positions over the last K steps, the last L actions, and with ``imu_history`` the pelvis
    accelerometer (in g); what the real robot measures. Its components: :func:`proprio_components`."""
    terms = {
        "projected_gravity": ObsTerm(obs.projected_gravity, noise_std=0.05, mirror=mir.vectors),
        "root_ang_vel_b": ObsTerm(obs.root_ang_vel_b, noise_std=0.2, scale=0.25, mirror=mir.pseudovectors),
        "joint_pos_rel": ObsTerm(obs.joint_pos_rel, noise_std=0.01, history=ob.joint_pos_history, mirror=mir.joints),
        "last_action": ObsTerm(obs.last_action, history=ob.action_history, mirror=mir.joints),
    }
    if ob.imu_history:  # after the others: a checkpoint without it widens (zero weights)
        terms["imu_accel_b"] = ObsTerm(obs.imu_accel_b, noise_std=0.05, scale=1.0 / STANDARD_GRAVITY_M_S2,
                                       history=ob.imu_history, mirror=mir.vectors)
    return terms


def proprio_components(ob: ObservationsCfg) -> dict[str, Callable[..., Component]]:
    """The per-world state :func:`proprio_group`'s terms need (the accelerometer's last velocity)."""
    return {imu.ACCELEROMETER: imu.Accelerometer} if ob.imu_history else {}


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
    imu_history: int = 0
    """Steps of the pelvis accelerometer's reading in ``proprio`` (0: not observed)."""
    noise: bool = True
    """Each term's Gaussian noise (off for evaluation)."""
    gait_clock_period_s: float = 0.0
    """Period (s) of the gait clock in group ``gait_clock`` (``ceer_envs.mdp.gait``: (sin, cos) of
    the episode's time over it), which a walker trained with one reads; 0: no clock."""

    def __post_init__(self) -> None:
        for name in ("joint_pos_history", "action_history"):
            if getattr(self, name) < 1:
                raise ValueError(f"task.observations.{name}: {getattr(self, name)}; expected at least 1")
        if self.gait_clock_period_s < 0:
            raise ValueError(f"task.observations.gait_clock_period_s: {self.gait_clock_period_s}; expected 0 "
                             "(no clock) or a positive period (s)")
        if self.imu_history < 0:
            raise ValueError(f"task.observations.imu_history: {self.imu_history}; expected 0 (no accelerometer) "
                             "or more steps")


class RewardWeights:
    """Base of a task's reward settings: every ``float`` field is the weight of the reward term of
    that name, but those named in ``PARAMETERS`` (and every other field) are the terms' parameters."""

    PARAMETERS: ClassVar[tuple[str, ...]] = ()

    def weights(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)
                if f.type in ("float", float) and f.name not in self.PARAMETERS}
