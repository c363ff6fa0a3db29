"""AMASS clips (SMPL-H parameters) to joint positions, with the user's body model.

AMASS files cannot be downloaded here: the user supplies both the clip and the body
model (``model.npz`` of SMPL-H: ``v_template`` (V, 3), ``shapedirs`` (V, 3, B),
``J_regressor`` (J, V), ``kintree_table`` (2, J)). Only joint positions are needed for
retargeting, so no skinning is done: the rest joints of the subject are
J = J_regressor (v_template + shapedirs betas), and forward kinematics along the tree
with the axis-angle ``poses`` gives every joint's world position.

Clip keys: ``poses`` (T, 3 J) axis-angle, ``trans`` (T, 3), ``betas`` (B',), and
``mocap_framerate`` (or ``mocap_frame_rate``); z up, metres (AMASS convention).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ceer_envs import math_np
from ceer_envs.motion.clip import MotionFormatError
from ceer_envs.motion.retarget import Skeleton

SMPL_BODY = ("pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
             "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
             "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist")
SMPLH_KINEMATIC = Skeleton(
    "smplh_kinematic", SMPL_BODY + tuple(f"hand_{i}" for i in range(30)),
    "pelvis", ("left_hip", "right_hip"), ("left_knee", "right_knee"), ("left_ankle", "right_ankle"),
    ("left_shoulder", "right_shoulder"), ("left_elbow", "right_elbow"), ("left_wrist", "right_wrist"),
)
"""SMPL-H joints in the model's kinematic order (22 body joints, then 30 hand joints)."""


def _need(npz, path: Path, key: str, ndim: int) -> np.ndarray:
    if key not in npz.files:
        raise MotionFormatError(path, key, f"present (the file has {sorted(npz.files)})")
    try:
        arr = npz[key]
    except ValueError:
        raise MotionFormatError(path, key, "a numeric array, got an object array") from None
    if arr.dtype.kind not in "fiu" or arr.ndim != ndim:
        raise MotionFormatError(path, key, f"a {ndim}-D numeric array, got {arr.dtype} of shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise MotionFormatError(path, key, "finite values")
    return arr.astype(float)


def rodrigues(aa: np.ndarray) -> np.ndarray:
    """Rotation matrices of axis-angle vectors. Shape: (..., 3) -> (..., 3, 3)"""
    q = math_np.rotvec_to_quat(aa)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def read_body_model(path: str | Path) -> dict[str, np.ndarray]:
    path = Path(path)
    with np.load(path, allow_pickle=False) as npz:
        model = {k: _need(npz, path, k, nd) for k, nd in
                 (("v_template", 2), ("shapedirs", 3), ("J_regressor", 2), ("kintree_table", 2))}
    v, j = model["v_template"].shape[0], model["J_regressor"].shape[0]
    if model["shapedirs"].shape[:2] != (v, 3) or model["J_regressor"].shape[1] != v:
        raise MotionFormatError(path, "shapedirs", f"(V={v}, 3, B) with J_regressor (J, {v})")
    if model["kintree_table"].shape != (2, j):
        raise MotionFormatError(path, "kintree_table", f"shape (2, {j})")
    return model


def amass_joint_positions(clip_path: str | Path, body_model: dict[str, np.ndarray]) -> tuple[np.ndarray, float]:
    """World joint positions (T, J, 3) and the frame rate of an AMASS clip."""
    path = Path(clip_path)
    with np.load(path, allow_pickle=False) as npz:
        poses = _need(npz, path, "poses", 2)
        trans = _need(npz, path, "trans", 2)
        betas = _need(npz, path, "betas", 1)
        rate_key = "mocap_framerate" if "mocap_framerate" in npz.files else "mocap_frame_rate"
        fps = float(_need(npz, path, rate_key, 0))
    parents = body_model["kintree_table"][0].astype(int)
    j = len(parents)
    if poses.shape[1] < 3 * j:
        raise MotionFormatError(path, "poses", f"(T, >= {3 * j}) axis-angle values for {j} joints, got {poses.shape}")
    if trans.shape != (poses.shape[0], 3):
        raise MotionFormatError(path, "trans", f"shape ({poses.shape[0]}, 3), got {trans.shape}")
    nb = min(len(betas), body_model["shapedirs"].shape[2])
    verts = body_model["v_template"] + body_model["shapedirs"][:, :, :nb] @ betas[:nb]
    rest = body_model["J_regressor"] @ verts  # (J, 3)
    rot = rodrigues(poses[:, : 3 * j].reshape(-1, j, 3))  # (T, J, 3, 3)
    t = poses.shape[0]
    world_r = np.empty((t, j, 3, 3))
    world_p = np.empty((t, j, 3))
    for k in range(j):
        p = parents[k]
        if k == 0 or p < 0 or p >= j:
            world_r[:, k] = rot[:, k]
            world_p[:, k] = rest[k] + trans
        else:
            world_r[:, k] = world_r[:, p] @ rot[:, k]
            world_p[:, k] = world_p[:, p] + np.einsum("tij,j->ti", world_r[:, p], rest[k] - rest[p])
    return world_p, fps
