"""Events: resets and interval disturbances, ``f(env, ids, **params) -> None``."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv


def reset_default_pose(
    env: CeerVectorEnv,
    ids: np.ndarray,
    joint_pos_noise_rad: float = 0.0,
    root_vel_noise: float = 0.0,
    yaw_range_rad: float = np.pi,
) -> None:
    """Stand in the default pose at the origin with random heading and small noise."""
    n = len(ids)
    qpos = np.repeat(env.stand_qpos[None], n, axis=0)
    yaw = env.rng.uniform(-yaw_range_rad, yaw_range_rad, n)
    qpos[:, 3:7] = math_np.quat_from_yaw(yaw)
    noise = env.rng.uniform(-joint_pos_noise_rad, joint_pos_noise_rad, (n, env.num_actions))
    qpos[:, 7:] = np.clip(qpos[:, 7:] + noise, env.joint_range[:, 0], env.joint_range[:, 1])
    qvel = np.zeros((n, env.model.nv))
    qvel[:, :6] = env.rng.uniform(-root_vel_noise, root_vel_noise, (n, 6))
    env.sim.set_state(ids, qpos, qvel, qpos[:, 7:])


PUSH_EVENT = "push"
"""The name every task gives its pelvis-kick interval event (:func:`push_root`)."""


def push_root(env: CeerVectorEnv, ids: np.ndarray, max_speed_xy: float = 0.5, max_speed_z: float = 0.0) -> None:
    """Kick the pelvis: add a random velocity (world frame, m/s) to its free joint."""
    kick = draw_kick(env.rng, len(ids), max_speed_xy, max_speed_z)
    env.sim.qvel[ids, 0:3] += kick
    env.sim.refresh(ids)
    env.push_vel_w[ids] = kick


def draw_kick(rng: np.random.Generator, n: int, max_speed_xy: float, max_speed_z: float = 0.0) -> np.ndarray:
    """``n`` pelvis kicks (world frame, m/s): x and y uniform in +-max_speed_xy, z in +-max_speed_z."""
    kick = np.zeros((n, 3))
    kick[:, :2] = rng.uniform(-max_speed_xy, max_speed_xy, (n, 2))
    kick[:, 2] = rng.uniform(-max_speed_z, max_speed_z, n)
    return kick
