"""The left-right mirror image of a motion clip (about the world's x-z plane).

Joints: the twin joint's value, negated for roll and yaw joints (``ceer_envs.mirror``).
Bodies: the twin body's (``left_*`` <-> ``right_*``) positions and linear velocities with
y negated, orientations (w, x, y, z) -> (w, -x, y, -z), angular velocities (-x, y, -z).
"""

from __future__ import annotations

import numpy as np

from ceer_envs.mirror import apply, joints, mirror_joint_name
from ceer_envs.motion.clip import MotionClip

_VECTOR = np.array([1.0, -1.0, 1.0])
_PSEUDOVECTOR = np.array([-1.0, 1.0, -1.0])
_QUAT = np.array([1.0, -1.0, 1.0, -1.0])


def mirror_clip(clip: MotionClip, suffix: str = "_mirrored") -> MotionClip:
    """The clip's mirror image, in the library's joint order, named ``name + suffix``."""
    c = clip.in_joint_order()
    jm = joints(c.joint_pos.shape[1])
    twin = np.array([c.body_names.index(mirror_joint_name(b)) for b in c.body_names])
    return MotionClip(
        c.fps, apply(c.joint_pos, jm), apply(c.joint_vel, jm),
        c.body_pos_w[:, twin] * _VECTOR, c.body_quat_w[:, twin] * _QUAT,
        c.body_lin_vel_w[:, twin] * _VECTOR, c.body_ang_vel_w[:, twin] * _PSEUDOVECTOR,
        c.joint_names, c.body_names, f"{c.name}{suffix}", {})
