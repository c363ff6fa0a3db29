"""Views of the robot state in the batched arrays (free-joint root first)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv


def root_pos_w(env: CeerVectorEnv) -> np.ndarray:
    """Pelvis position in the world frame (m). Shape: (N, 3)"""
    return env.sim.qpos[:, 0:3]


def root_quat_w(env: CeerVectorEnv) -> np.ndarray:
    """Pelvis orientation (w, x, y, z) in the world frame. Shape: (N, 4)"""
    return env.sim.qpos[:, 3:7]


def root_lin_vel_w(env: CeerVectorEnv) -> np.ndarray:
    """Pelvis linear velocity in the world frame (m/s). Shape: (N, 3)"""
    return env.sim.qvel[:, 0:3]


def root_ang_vel_b(env: CeerVectorEnv) -> np.ndarray:
    """Pelvis angular velocity in the pelvis frame (rad/s); MuJoCo's free-joint convention."""
    return env.sim.qvel[:, 3:6]


def root_lin_vel_b(env: CeerVectorEnv) -> np.ndarray:
    return math_np.quat_rotate_inverse(root_quat_w(env), root_lin_vel_w(env))


def joint_pos(env: CeerVectorEnv) -> np.ndarray:
    """Actuated joint positions in JOINT_NAMES order (rad). Shape: (N, 29)"""
    return env.sim.qpos[:, 7:]


def joint_vel(env: CeerVectorEnv) -> np.ndarray:
    return env.sim.qvel[:, 6:]


def body_pos_w(env: CeerVectorEnv) -> np.ndarray:
    """Body origins in the world frame, world body excluded (index 0 = pelvis). Shape: (N, B, 3)"""
    return env.sim.xpos[:, 1:]


def body_quat_w(env: CeerVectorEnv) -> np.ndarray:
    return env.sim.xquat[:, 1:]


def body_ang_vel_w(env: CeerVectorEnv) -> np.ndarray:
    """Angular velocity of each body in the world frame (rad/s). Shape: (N, B, 3)"""
    return env.sim.cvel[:, 1:, 0:3]


def body_lin_vel_w(env: CeerVectorEnv) -> np.ndarray:
    """Linear velocity of each body origin in the world frame (m/s). Shape: (N, B, 3)

    MuJoCo's ``cvel`` is the spatial velocity at the subtree centre of mass of the
    body's kinematic-tree root: v(p) = v_c + w x (p - c).
    """
    root = env.model.body_rootid[1:]
    c = env.sim.subtree_com[:, root]
    w = env.sim.cvel[:, 1:, 0:3]
    return env.sim.cvel[:, 1:, 3:6] + math_np.cross(w, env.sim.xpos[:, 1:] - c)


def heading_quat_w(env: CeerVectorEnv) -> np.ndarray:
    """Yaw-only quaternion of the pelvis (the heading frame). Shape: (N, 4)"""
    return math_np.quat_from_yaw(math_np.yaw_from_quat(root_quat_w(env)))


def to_heading(env: CeerVectorEnv, v_w: np.ndarray) -> np.ndarray:
    """World vectors (N, ..., 3) in the robot's heading frame."""
    h = heading_quat_w(env)
    h = h.reshape(h.shape[0], *([1] * (v_w.ndim - 2)), 4)
    return math_np.quat_rotate_inverse(np.broadcast_to(h, v_w.shape[:-1] + (4,)), v_w)
