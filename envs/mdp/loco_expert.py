"""What a pretrained G1 locomotion expert reads: the observation group ``loco_expert``.

The walker of ``stage=walker`` learns from an expert (``ceer_rl.walk_expert``): holosoma's PPO
locomotion policy for the G1 (``holosoma-inference==0.1.3``, ``loco-g1-29dof``), which runs the
same drives (kp, kd), default pose and 50 Hz control as this project. The group gives it its own
input, 100 numbers, its terms in the alphabetical order it concatenates them:

* ``actions`` (29): the env's last action in the expert's units (joint target offsets over
  ``EXPERT_ACTION_SCALE_RAD``), ``env.action_scale * a / 0.25``;
* ``base_ang_vel`` (3): the pelvis's angular velocity in its frame, times 0.25;
* ``command_ang_vel`` (1), ``command_lin_vel`` (2): the walking command's turning rate (rad/s)
  and (vx, vy) in the heading frame (m/s), as the command drives the env now (ramped), each
  clipped to the range the expert was trained on (``EXPERT_COMMAND_LIMIT``): beyond it, the label
  is the expert's gait at its limit, not an extrapolation of its network;
* ``cos_phase``, ``sin_phase`` (2 each): each foot's gait phase (left, right) in [-pi, pi): the
  left foot's is 2 pi times the env's gait clock (``ceer_envs.mdp.gait``, period
  ``gait_clock_period_s``), the right's half a cycle on, both pi while the command is still;
* ``dof_pos`` (29): joint positions less the default pose (rad); ``dof_vel`` (29): joint
  velocities times 0.05; ``projected_gravity`` (3): gravity's direction in the pelvis frame.

The walker itself reads none of it (its actor reads ``proprio``, ``command_ee`` and
``gait_clock``): the group is the expert's input, for the labels the walker learns from.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import mirror as mir
from ceer_envs.mdp import gait
from ceer_envs.mdp import observations as obs
from ceer_envs.mdp import velocity_command as vcmd
from ceer_envs.terms import ObsTerm

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv

LOCO_EXPERT = "loco_expert"
EXPERT_ACTION_SCALE_RAD = 0.25
"""The expert's joint target offset per unit action (rad), every joint."""
EXPERT_COMMAND_LIMIT = 1.0
"""The expert's command range, each of vx (m/s), vy (m/s) and the turning rate (rad/s) in
[-1, 1] (holosoma's metadata)."""
STILL_BELOW = 0.01
"""A command whose (vx, vy) and turning rate are both under this in norm is still: both feet's
phases are pi (the expert stands)."""


def expert_phase(time_s: np.ndarray, period_s: float, velocity: np.ndarray) -> np.ndarray:
    """Each foot's (left, right) phase in [-pi, pi) at ``time_s`` on a clock of ``period_s``, both
    pi where ``velocity`` (N, 3) is still. Shape: (N, 2)"""
    left = 2.0 * np.pi * gait.gait_phase(time_s, period_s)
    phase = np.mod(np.stack([left, left + np.pi], axis=-1) + np.pi, 2.0 * np.pi) - np.pi
    still = (np.linalg.norm(velocity[:, 0:2], axis=1) < STILL_BELOW) & (np.abs(velocity[:, 2]) < STILL_BELOW)
    phase[still] = np.pi
    return phase


def _phase(env: CeerVectorEnv, period_s: float) -> np.ndarray:
    return expert_phase(gait.episode_time_s(env), period_s, vcmd.velocity_command_of(env).velocity)


def expert_last_action(env: CeerVectorEnv) -> np.ndarray:
    """The env's last action in the expert's units. Shape: (N, 29)"""
    return obs.last_action(env) * (env.action_scale / EXPERT_ACTION_SCALE_RAD)


def command_lin_vel(env: CeerVectorEnv) -> np.ndarray:
    """The command's (vx, vy) in the heading frame (m/s), clipped to the expert's range. Shape: (N, 2)"""
    return np.clip(vcmd.commanded_velocity(env)[:, 0:2], -EXPERT_COMMAND_LIMIT, EXPERT_COMMAND_LIMIT)


def command_ang_vel(env: CeerVectorEnv) -> np.ndarray:
    """The command's turning rate (rad/s), clipped to the expert's range. Shape: (N, 1)"""
    return np.clip(vcmd.commanded_velocity(env)[:, 2:3], -EXPERT_COMMAND_LIMIT, EXPERT_COMMAND_LIMIT)


def sin_phase(env: CeerVectorEnv, period_s: float) -> np.ndarray:
    return np.sin(_phase(env, period_s))


def cos_phase(env: CeerVectorEnv, period_s: float) -> np.ndarray:
    return np.cos(_phase(env, period_s))


def _planar_velocity(width: int) -> mir.Mirror:
    return np.arange(width), np.tile([1.0, -1.0], width // 2)


def _feet_swapped(width: int) -> mir.Mirror:
    """(left, right) values of the feet: swapped (the mirrored left foot is the right one)."""
    return np.array([1, 0]), np.ones(2)


def expert_group(period_s: float) -> dict[str, dict[str, ObsTerm]]:
    """The group ``loco_expert`` (see the module docstring) on a gait clock of ``period_s``."""
    if not period_s > 0:
        raise ValueError(f"task.observations.gait_clock_period_s: {period_s}; the loco_expert group needs the "
                         "gait clock its phases run on (a positive period in s; holosoma's expert: 1.0)")
    clock = {"period_s": period_s}
    terms = {
        "actions": ObsTerm(expert_last_action, mirror=mir.joints),
        "base_ang_vel": ObsTerm(obs.root_ang_vel_b, scale=0.25, mirror=mir.pseudovectors),
        "command_ang_vel": ObsTerm(command_ang_vel, mirror=lambda w: (np.arange(w), -np.ones(w))),
        "command_lin_vel": ObsTerm(command_lin_vel, mirror=_planar_velocity),
        "cos_phase": ObsTerm(cos_phase, params=clock, mirror=_feet_swapped),
        "dof_pos": ObsTerm(obs.joint_pos_rel, mirror=mir.joints),
        "dof_vel": ObsTerm(obs.joint_vel, scale=0.05, mirror=mir.joints),
        "projected_gravity": ObsTerm(obs.projected_gravity, mirror=mir.vectors),
        "sin_phase": ObsTerm(sin_phase, params=clock, mirror=_feet_swapped),
    }
    return {LOCO_EXPERT: terms}
