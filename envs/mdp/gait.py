"""A gait clock: a phase that runs with time, and the feet's contact schedule it sets.

The clock's phase is ``frac(t / period_s)`` of the episode's time ``t`` (s), so a deployment
computes it from the time since the controller started (:func:`gait_clock_features`). The left
foot's cycle starts at phase 0, the right's half a period later; each foot stands for the first
``stance_share`` of its cycle and swings for the rest. While the command travels,
``gait_contact`` pays the feet for matching the schedule (:func:`gait_contact_match`); while it
stands still it pays nothing. The policy reads the clock as (sin, cos) of 2 pi phase
(``gait_clock``); the mirror of the clock is the clock half a period on, its negation. The
walker's expert reads its feet's phases off the same clock (``ceer_envs.mdp.loco_expert``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ceer_envs.mdp.locomotion import FEET
from ceer_envs.mdp.velocity_command import velocity_command_of
from ceer_envs.terms import ObsTerm

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv

GAIT_CLOCK = "gait_clock"
"""The clock's observation group (and term) name."""


@dataclass
class GaitCfg:
    """The schedule ``gait_contact`` pays for (``task.gait``); the clock's period is
    ``task.observations.gait_clock_period_s``, which the policy reads the clock at."""

    stance_share: float = 0.6
    """Share of a foot's cycle on the ground; the rest it swings (both feet stand for
    ``stance_share - 0.5`` of each half period)."""

    def __post_init__(self) -> None:
        if not 0.5 <= self.stance_share < 1.0:
            raise ValueError(f"task.gait.stance_share: {self.stance_share}; expected a share in [0.5, 1) "
                             "(at least one foot on the ground)")

def gait_phase(time_s: np.ndarray, period_s: float) -> np.ndarray:
    """The clock's phase in [0, 1) at ``time_s``. Shape: that of ``time_s``"""
    return np.mod(np.asarray(time_s, dtype=np.float64) / period_s, 1.0)


def gait_clock_features(time_s: np.ndarray, period_s: float) -> np.ndarray:
    """What the policy reads of the clock: (sin, cos) of 2 pi phase. Shape: (*time_s.shape, 2)"""
    angle = 2.0 * np.pi * gait_phase(time_s, period_s)
    return np.stack([np.sin(angle), np.cos(angle)], axis=-1)


def foot_phases(time_s: np.ndarray, period_s: float) -> np.ndarray:
    """Each foot's phase in its own cycle (left, right). Shape: (N, 2)"""
    phase = gait_phase(time_s, period_s)
    return np.stack([phase, np.mod(phase + 0.5, 1.0)], axis=-1)


def scheduled_stance(time_s: np.ndarray, period_s: float, stance_share: float) -> np.ndarray:
    """Whether the schedule has each foot on the ground (left, right). Shape: (N, 2)"""
    return foot_phases(time_s, period_s) < stance_share


def episode_time_s(env: CeerVectorEnv) -> np.ndarray:
    """Each world's time since its episode began (s). Shape: (N,)"""
    return env.episode_length * env.step_dt


# --------------------------------------------------------------------------- terms
def gait_clock(env: CeerVectorEnv, period_s: float) -> np.ndarray:
    """Observation: the clock's (sin, cos) (:func:`gait_clock_features`). Shape: (N, 2)"""
    return gait_clock_features(episode_time_s(env), period_s)


def gait_clock_mirror(width: int) -> tuple[np.ndarray, np.ndarray]:
    """The mirrored clock runs half a period on, the feet's roles swapped: (-sin, -cos)."""
    return np.arange(width), -np.ones(width)


def clock_groups(period_s: float) -> dict[str, dict[str, ObsTerm]]:
    """The observation group ``gait_clock`` of a task whose clock runs at ``period_s``; none at 0."""
    if period_s == 0.0:
        return {}
    return {GAIT_CLOCK: {GAIT_CLOCK: ObsTerm(gait_clock, params={"period_s": period_s}, mirror=gait_clock_mirror)}}


def gait_contact_match(env: CeerVectorEnv, period_s: float, stance_share: float) -> np.ndarray:
    """Feet (0 to 2) whose contact matches the schedule (on the ground in stance, off it in swing)
    while the command travels; 0 while it stands still. Shape: (N,)"""
    stance = scheduled_stance(episode_time_s(env), period_s, stance_share)
    match = np.sum(env.components[FEET].contact == stance, axis=1)
    return match * velocity_command_of(env).moving()
