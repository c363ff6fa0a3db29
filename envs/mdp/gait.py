"""A gait clock: a phase that runs with time, the feet's contact schedule and leg swing it sets.

The clock's phase is ``frac(t / period_s)`` of the episode's time ``t`` (s), so a deployment
computes it from the time since the controller started (:func:`gait_clock_features`). The left
foot's cycle starts at phase 0, the right's half a period later; each foot stands for the first
``stance_share`` of its cycle and swings for the rest. While the command travels, the schedule
pays the feet for matching it (:func:`gait_contact_match`) and the legs for following a swing
pattern (:func:`gait_leg_pattern_exp`: hip pitch, knee and ankle pitch offsets of (-1, 2, -1)
times a half sine, which lifts the foot and keeps its sole parallel to the floor) and, where
``GaitCfg.stride_leg_length_m`` is set, a stride that carries the commanded velocity
(:func:`stride_offsets_rad`: each stance foot sweeps from front to back under the hip as far as
the pelvis travels while it stands, and turns by the heading the pelvis turns; its swing brings it
forward again); while it stands still nothing here pays. The policy reads the clock as (sin, cos) of 2 pi phase
(``gait_clock``); the mirror of the clock is the clock half a period on, its negation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ceer_envs.mdp import state
from ceer_envs.mdp.locomotion import FEET, _joint_ids
from ceer_envs.mdp.velocity_command import velocity_command_of
from ceer_envs.terms import ObsTerm
from ceer_robots.g1 import JOINT_NAMES

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv

GAIT_CLOCK = "gait_clock"
"""The clock's observation group (and term) name."""
LEG_SWING_JOINTS = (
    ("left_hip_pitch_joint", "left_knee_joint", "left_ankle_pitch_joint"),
    ("right_hip_pitch_joint", "right_knee_joint", "right_ankle_pitch_joint"),
)
"""Per foot (left, right): the joints the swing pattern bends."""
SWING_PATTERN = np.array([-1.0, 2.0, -1.0])
"""Offsets of (hip pitch, knee, ankle pitch) per radian of swing: the thigh forward, the knee
twice as bent, the ankle back, so that the sole stays parallel to the floor."""
LEG_JOINTS = tuple(n for n in JOINT_NAMES if any(k in n for k in ("hip", "knee", "ankle")))
"""The 12 leg joints the pattern is judged on."""


@dataclass
class GaitCfg:
    """The schedule the gait rewards pay for (``task.gait``); the clock's period is
    ``task.observations.gait_clock_period_s``, which the policy reads the clock at."""

    stance_share: float = 0.6
    """Share of a foot's cycle on the ground; the rest it swings (both feet stand for
    ``stance_share - 0.5`` of each half period)."""
    swing_amplitude_rad: float = 0.3
    """Peak hip-pitch offset of the swing pattern (the knee bends twice this)."""
    stride_leg_length_m: float = 0.0
    """The hip-to-ankle length (m) the stride's sweep is worked out for (:func:`stride_amplitudes_rad`;
    the G1's is 0.60 at the default pose); 0: the pattern steps in place."""

    def __post_init__(self) -> None:
        if not 0.5 <= self.stance_share < 1.0:
            raise ValueError(f"task.gait.stance_share: {self.stance_share}; expected a share in [0.5, 1) "
                             "(at least one foot on the ground)")
        if self.swing_amplitude_rad < 0:
            raise ValueError(f"task.gait.swing_amplitude_rad: {self.swing_amplitude_rad}; expected >= 0")
        if self.stride_leg_length_m < 0:
            raise ValueError(f"task.gait.stride_leg_length_m: {self.stride_leg_length_m}; expected a length >= 0 "
                             "(m; 0: steps in place)")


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


def swing_lift(time_s: np.ndarray, period_s: float, stance_share: float) -> np.ndarray:
    """Each foot's swing as sin(pi s), s in [0, 1] its progress through its swing; 0 in stance.
    Shape: (N, 2)"""
    p = foot_phases(time_s, period_s)
    progress = np.clip((p - stance_share) / (1.0 - stance_share), 0.0, 1.0)
    return np.where(p >= stance_share, np.sin(np.pi * progress), 0.0)


def stride_sweep(time_s: np.ndarray, period_s: float, stance_share: float) -> np.ndarray:
    """Each foot's (left, right) place along its stride, from -1 (in front of the hip) to +1
    (behind it): linear through its stance (the pelvis moves over it at a constant speed), back
    to -1 through its swing as cos(pi s), s its progress. Shape: (N, 2)"""
    p = foot_phases(time_s, period_s)
    return np.where(p < stance_share, -1.0 + 2.0 * p / stance_share,
                    np.cos(np.pi * np.clip((p - stance_share) / (1.0 - stance_share), 0.0, 1.0)))


STRIDE_PATTERN = {"pitch": {"hip_pitch": 1.0, "ankle_pitch": -1.0},
                  "roll": {"hip_roll": -1.0, "ankle_roll": 1.0},
                  "yaw": {"hip_yaw": -1.0}}
"""Per stride amplitude (pitch, roll, yaw; :func:`stride_amplitudes_rad`), each leg joint's offset
per radian at the back of the stride (+1 of :func:`stride_sweep`): a positive hip pitch (about +y)
puts the foot behind the hip, the ankle undoes it so the sole stays flat; a positive hip roll
(about +x) puts it to the left, so a leftward travel sweeps it from left to right; a positive hip
yaw turns the toes left, and a pelvis turning left over a planted foot turns them right of it."""


def stride_offsets_per_rad() -> np.ndarray:
    """:data:`STRIDE_PATTERN` as a (3 amplitudes, 2 feet, 29 joints) array (``JOINT_NAMES`` order)."""
    out = np.zeros((len(STRIDE_PATTERN), 2, len(JOINT_NAMES)))
    for k, joints in enumerate(STRIDE_PATTERN.values()):
        for foot, side in enumerate(("left", "right")):
            for joint, per_rad in joints.items():
                out[k, foot, JOINT_NAMES.index(f"{side}_{joint}_joint")] = per_rad
    return out


def stride_amplitudes_rad(velocity: np.ndarray, stance_time_s: float, leg_length_m: float) -> np.ndarray:
    """The stride's half amplitudes (pitch, roll, yaw; rad) for heading-frame velocities
    (vx, vy in m/s, yaw rate in rad/s; (N, 3)): a foot stands for ``stance_time_s`` while the
    pelvis passes over it, so it sweeps v T from front to back, asin(v T / 2 L) either side of the
    hip for a rigid leg of ``leg_length_m`` (at most a quarter turn), and turns by w T, w T / 2
    either side. Shape: (N, 3)"""
    v = np.asarray(velocity, dtype=np.float64)
    half = 0.5 * stance_time_s
    return np.stack([np.arcsin(np.clip(v[:, 0] * half / leg_length_m, -1.0, 1.0)),
                     np.arcsin(np.clip(v[:, 1] * half / leg_length_m, -1.0, 1.0)), v[:, 2] * half], axis=1)


def stride_offsets_rad(time_s: np.ndarray, velocity: np.ndarray, period_s: float, cfg: GaitCfg) -> np.ndarray:
    """The leg joints' stride offsets (``JOINT_NAMES`` order, rad) at ``time_s`` for the
    velocities (N, 3); 0 where ``cfg.stride_leg_length_m`` is 0. Shape: (N, 29)"""
    if cfg.stride_leg_length_m == 0.0:
        return np.zeros((len(np.atleast_1d(time_s)), len(JOINT_NAMES)))
    amp = stride_amplitudes_rad(velocity, cfg.stance_share * period_s, cfg.stride_leg_length_m)
    sweep = stride_sweep(time_s, period_s, cfg.stance_share)
    return np.einsum("nk,nf,kfj->nj", amp, sweep, stride_offsets_per_rad())


def episode_time_s(env: CeerVectorEnv) -> np.ndarray:
    """Each world's time since its episode began (s). Shape: (N,)"""
    return env.episode_length * env.step_dt


def swing_offsets_rad(amplitude_rad: float) -> np.ndarray:
    """Each foot's (left, right) joint offsets at the peak of its swing (``JOINT_NAMES`` order,
    rad): ``amplitude_rad`` times ``SWING_PATTERN`` on its leg's swing joints. Shape: (2, 29)"""
    out = np.zeros((2, len(JOINT_NAMES)))
    for foot, names in enumerate(LEG_SWING_JOINTS):
        out[foot, [JOINT_NAMES.index(n) for n in names]] = amplitude_rad * SWING_PATTERN
    return out


def leg_pattern_targets(env: CeerVectorEnv, period_s: float, cfg: GaitCfg) -> np.ndarray:
    """The 12 leg joints' positions the pattern asks for (``LEG_JOINTS`` order, rad): the
    default pose plus each swinging leg's offsets and the stride of the commanded velocity.
    Shape: (N, 12)"""
    t = episode_time_s(env)
    offsets = swing_lift(t, period_s, cfg.stance_share) @ swing_offsets_rad(cfg.swing_amplitude_rad)
    offsets = offsets + stride_offsets_rad(t, velocity_command_of(env).velocity, period_s, cfg)
    return (env.default_joint_pos + offsets)[:, _joint_ids(LEG_JOINTS)]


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


def gait_leg_pattern_exp(env: CeerVectorEnv, period_s: float, cfg: GaitCfg, sigma_rad: float = 0.5) -> np.ndarray:
    """exp(-|q_legs - q_pattern|^2 / sigma^2) over the 12 leg joints against
    :func:`leg_pattern_targets`, while the command travels; 0 while it stands still. Shape: (N,)"""
    err = state.joint_pos(env)[:, _joint_ids(LEG_JOINTS)] - leg_pattern_targets(env, period_s, cfg)
    return np.exp(-np.sum(err**2, axis=1) / sigma_rad**2) * velocity_command_of(env).moving()
