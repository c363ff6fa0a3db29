"""Reward terms: each returns an unweighted value per world. Shape: (N,)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np
from ceer_envs.mdp import state

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv


def alive(env: CeerVectorEnv) -> np.ndarray:
    """1 for every world that did not fail at this step."""
    return (~env.terminated).astype(np.float64)


def terminated(env: CeerVectorEnv) -> np.ndarray:
    """1 for worlds that failed at this step (use a negative weight)."""
    return env.terminated.astype(np.float64)


def terminated_by(env: CeerVectorEnv, terms: tuple[str, ...]) -> np.ndarray:
    """1 for worlds that ended at this step by one of the termination terms named in ``terms``.

    With a negative weight it is a penalty for one kind of failure on top of ``terminated``'s,
    e.g. ``terms=("anchor_height", "anchor_orientation")`` for falls only.
    """
    masks = env.terminations.masks
    unknown = [t for t in terms if t not in masks]
    if unknown:
        raise KeyError(f"terminated_by: {unknown} are not termination terms of this task; "
                       f"expected some of {sorted(masks)}")
    out = np.zeros(env.num_envs, dtype=bool)
    for t in terms:
        out |= masks[t]
    return (out & env.terminated).astype(np.float64)


def upright_exp(env: CeerVectorEnv, sigma: float = 0.25) -> np.ndarray:
    """exp(-|g_xy|^2 / sigma^2) of the pelvis-frame gravity's tilt components."""
    g = math_np.projected_gravity(state.root_quat_w(env))
    return np.exp(-np.sum(g[:, :2] ** 2, axis=1) / sigma**2)


def root_height_exp(env: CeerVectorEnv, target_m: float, sigma: float = 0.1) -> np.ndarray:
    return np.exp(-((state.root_pos_w(env)[:, 2] - target_m) ** 2) / sigma**2)


def default_pose_exp(env: CeerVectorEnv, sigma: float = 0.5) -> np.ndarray:
    """exp(-|q - q_default|^2 / sigma^2) over all joints."""
    err = state.joint_pos(env) - env.default_joint_pos
    return np.exp(-np.sum(err**2, axis=1) / sigma**2)


def root_lin_vel_xy_l2(env: CeerVectorEnv) -> np.ndarray:
    return np.sum(state.root_lin_vel_w(env)[:, :2] ** 2, axis=1)


def root_ang_vel_l2(env: CeerVectorEnv) -> np.ndarray:
    return np.sum(state.root_ang_vel_b(env) ** 2, axis=1)


def joint_vel_l2(env: CeerVectorEnv) -> np.ndarray:
    return np.sum(state.joint_vel(env) ** 2, axis=1)


def action_rate_l2(env: CeerVectorEnv) -> np.ndarray:
    return np.sum((env.action - env.prev_action) ** 2, axis=1)


def torque_l2(env: CeerVectorEnv) -> np.ndarray:
    return np.sum(env.sim.actuator_force**2, axis=1)


def joint_limit_l1(env: CeerVectorEnv, margin_frac: float = 0.05) -> np.ndarray:
    """Summed distance (rad) by which joints enter the outer ``margin_frac`` of their range."""
    lo, hi = env.joint_range[:, 0], env.joint_range[:, 1]
    margin = margin_frac * (hi - lo)
    q = state.joint_pos(env)
    return np.sum(np.clip(lo + margin - q, 0.0, None) + np.clip(q - (hi - margin), 0.0, None), axis=1)
