"""Motion library: reference clips of the G1 in the mjlab / BeyondMimic npz format.

A clip holds joint positions and velocities and the world poses and velocities of
every body, at a fixed frame rate; body 0 is the pelvis (the root). See
:mod:`ceer_envs.motion.clip` for the format and its validation.
"""

from ceer_envs.motion.clip import MotionClip, MotionFormatError, load_motion, save_motion
from ceer_envs.motion.kinematics import G1Kinematics

__all__ = ["G1Kinematics", "MotionClip", "MotionFormatError", "load_motion", "save_motion"]
