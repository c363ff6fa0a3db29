"""The left-right mirror image of a motion clip (about the world's x-z plane).

Joints: the twin joint's value, negated for roll and yaw joints (``ceer_envs.mirror``).
Bodies: the twin body's (``left_*`` <-> ``right_*``) positions and linear velocities with
y negated, orientations (w, x, y, z) -> (w, -x, y, -z), angular velocities (-x, y, -z).
"""

from __future__ import annotations

import numpy as np

from ceer_envs.mirror import PSEUDOVECTOR_SIGN, QUAT_SIGN, VECTOR_SIGN, apply, joints, mirror_joint_name
from ceer_envs.motion.clip import MotionClip


def mirror_clip(clip: MotionClip, suffix: str = "_mirrored") -> MotionClip:
    """The clip's mirror image, in the library's joint order, named ``name + suffix``."""
    c = clip.in_joint_order()
    jm = joints(c.joint_pos.shape[1])
    twin = np.array([c.body_names.index(mirror_joint_name(b)) for b in c.body_names])
    return MotionClip(
        c.fps, apply(c.joint_pos, jm), apply(c.joint_vel, jm),
        c.body_pos_w[:, twin] * VECTOR_SIGN, c.body_quat_w[:, twin] * QUAT_SIGN,
        c.body_lin_vel_w[:, twin] * VECTOR_SIGN, c.body_ang_vel_w[:, twin] * PSEUDOVECTOR_SIGN,
        c.joint_names, c.body_names, f"{c.name}{suffix}", {})
