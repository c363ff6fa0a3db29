"""The Unitree G1 (29 DoF) as the project defines it: joints, drives, pose, frames, model."""

from ceer_robots.g1.definition import (
    DEFAULT_JOINT_POS,
    EE_SITES,
    IMU_SITE,
    JOINT_DRIVES,
    JOINT_NAMES,
    TOOL_OFFSETS_M,
    ActuatorGroup,
    CollisionSet,
    G1Options,
    actuator_groups,
    joint_indices,
    unknown_joints,
)
from ceer_robots.g1.model import build_g1_spec, compile_g1

__all__ = [
    "DEFAULT_JOINT_POS", "EE_SITES", "IMU_SITE", "JOINT_DRIVES", "JOINT_NAMES", "TOOL_OFFSETS_M",
    "ActuatorGroup", "CollisionSet", "G1Options", "actuator_groups", "build_g1_spec", "compile_g1",
    "joint_indices", "unknown_joints",
]
