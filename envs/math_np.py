"""Batched rotation helpers on numpy arrays. Quaternions are (w, x, y, z), unit norm."""

from __future__ import annotations

import numpy as np


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion). Shape: (..., 4)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b. Shape: (..., 4)."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack((
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ), axis=-1)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (broadcasting); several times faster than np.cross on small arrays."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v by quaternions q: R(q) v. Shapes: (..., 4), (..., 3)."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * cross(u, v)
    return v + w * t + cross(u, t)


def quat_rotate_inverse(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v by the inverse of q: R(q)^T v (world to body frame)."""
    return quat_rotate(quat_conj(q), v)


def yaw_from_quat(q: np.ndarray) -> np.ndarray:
    """Heading angle (rad) about world z of the body x axis. Shape: (...,)."""
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quat_from_yaw(yaw: np.ndarray) -> np.ndarray:
    """Rotation about world z by ``yaw`` (rad). Shape: (..., 4)."""
    half = 0.5 * np.asarray(yaw)
    zero = np.zeros_like(half)
    return np.stack((np.cos(half), zero, zero, np.sin(half)), axis=-1)


def projected_gravity(q: np.ndarray) -> np.ndarray:
    """Unit gravity direction (0, 0, -1) expressed in the body frame of q."""
    g = np.zeros(q.shape[:-1] + (3,))
    g[..., 2] = -1.0
    return quat_rotate_inverse(q, g)


def normalize(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, angle in [0, pi]) of unit quaternions. Shape: (..., 3)."""
    q = np.where(q[..., :1] < 0.0, -q, q)  # the same rotation with w >= 0
    sin_half = np.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(sin_half, q[..., :1])
    # angle / sin(angle / 2) -> 2 as the angle -> 0
    scale = np.where(sin_half > 1e-9, angle / np.maximum(sin_half, 1e-12), 2.0)
    return q[..., 1:] * scale


def rotvec_to_quat(v: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(half) / angle -> 1/2 as the angle -> 0
    k = np.where(angle > 1e-9, np.sin(half) / np.maximum(angle, 1e-12), 0.5)
    return np.concatenate((np.cos(half), v * k), axis=-1)


def quat_slerp(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Spherical interpolation from a (t=0) to b (t=1) along the shorter arc. t: (...,) or (..., 1)."""
    t = np.asarray(t, dtype=float)
    if t.ndim == a.ndim - 1:
        t = t[..., None]
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0.0, -b, b)
    dot = np.abs(dot)
    rel = quat_mul(quat_conj(a), b)
    return normalize(quat_mul(a, rotvec_to_quat(quat_to_rotvec(rel) * t)))


def wrap_angle(x: np.ndarray) -> np.ndarray:
    """Angle wrapped to [-pi, pi)."""
    return (np.asarray(x) + np.pi) % (2.0 * np.pi) - np.pi


def quat_from_matrix(m: np.ndarray) -> np.ndarray:
    """Unit quaternion (w >= 0) of rotation matrices. Shape: (..., 3, 3) -> (..., 4)."""
    import mujoco

    flat = np.asarray(m, dtype=float).reshape(-1, 9)
    out = np.empty((flat.shape[0], 4))
    for i, row in enumerate(flat):
        mujoco.mju_mat2Quat(out[i], row)
    out = np.where(out[:, :1] < 0.0, -out, out)
    return out.reshape(m.shape[:-2] + (4,))
