"""Data that defines the G1 for this project (no MuJoCo calls here).

Joint order is the order of the MJCF's depth-first traversal: left leg, right leg,
waist, left arm, right arm. Policies, motion files and the EE-root command all use it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from ceer_robots.motors import MOTOR_4010, MOTOR_5020, MOTOR_7520_14, MOTOR_7520_22, JointDrive

_LEG = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
_ARM = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_roll", "wrist_pitch", "wrist_yaw")

JOINT_NAMES: tuple[str, ...] = (
    *(f"left_{j}_joint" for j in _LEG),
    *(f"right_{j}_joint" for j in _LEG),
    "waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint",
    *(f"left_{j}_joint" for j in _ARM),
    *(f"right_{j}_joint" for j in _ARM),
)
"""The 29 actuated joints, in model order."""

_DRIVE_BY_SUFFIX: dict[str, JointDrive] = {
    "hip_pitch": JointDrive(MOTOR_7520_14),
    "hip_yaw": JointDrive(MOTOR_7520_14),
    "hip_roll": JointDrive(MOTOR_7520_22),
    "knee": JointDrive(MOTOR_7520_22),
    "ankle_pitch": JointDrive(MOTOR_5020, 2),
    "ankle_roll": JointDrive(MOTOR_5020, 2),
    "waist_yaw": JointDrive(MOTOR_7520_14),
    "waist_roll": JointDrive(MOTOR_5020, 2),
    "waist_pitch": JointDrive(MOTOR_5020, 2),
    "shoulder_pitch": JointDrive(MOTOR_5020),
    "shoulder_roll": JointDrive(MOTOR_5020),
    "shoulder_yaw": JointDrive(MOTOR_5020),
    "elbow": JointDrive(MOTOR_5020),
    "wrist_roll": JointDrive(MOTOR_5020),
    "wrist_pitch": JointDrive(MOTOR_4010),
    "wrist_yaw": JointDrive(MOTOR_4010),
}


def unknown_joints(names: Iterable[str]) -> list[str]:
    """The names among ``names`` that are not G1 joints (``JOINT_NAMES``), in their order."""
    return [n for n in names if n not in JOINT_NAMES]


def joint_indices(names: Iterable[str], where: str) -> tuple[int, ...]:
    """The ``JOINT_NAMES`` indices of ``names``; names that are not G1 joints are refused, naming
    ``where`` (the config field or argument that gave them)."""
    names = tuple(names)
    unknown = unknown_joints(names)
    if unknown:
        raise ValueError(f"{where}: {unknown} are not joints of the G1; expected names of "
                         f"ceer_robots.g1.JOINT_NAMES ({JOINT_NAMES[0]}, ...)")
    return tuple(JOINT_NAMES.index(n) for n in names)


def _suffix(joint: str) -> str:
    return joint.removeprefix("left_").removeprefix("right_").removesuffix("_joint")


JOINT_DRIVES: dict[str, JointDrive] = {j: _DRIVE_BY_SUFFIX[_suffix(j)] for j in JOINT_NAMES}
"""Drive (motor type and count) of every joint."""


@dataclass(frozen=True)
class ActuatorGroup:
    """Joints sharing one drive type; actions are scaled per group."""

    name: str
    drive: JointDrive
    joints: tuple[str, ...]


def actuator_groups() -> tuple[ActuatorGroup, ...]:
    """Group the joints by drive, in order of first appearance."""
    groups: dict[tuple[str, int], list[str]] = {}
    for j in JOINT_NAMES:
        d = JOINT_DRIVES[j]
        groups.setdefault((d.motor.name, d.count), []).append(j)
    return tuple(
        ActuatorGroup(f"{count}x{motor}" if count > 1 else motor, JOINT_DRIVES[js[0]], tuple(js))
        for (motor, count), js in groups.items()
    )


DEFAULT_JOINT_POS: dict[str, float] = {
    **{f"{s}_hip_pitch_joint": -0.312 for s in ("left", "right")},
    **{f"{s}_knee_joint": 0.669 for s in ("left", "right")},
    **{f"{s}_ankle_pitch_joint": -0.363 for s in ("left", "right")},
    **{f"{s}_shoulder_pitch_joint": 0.2 for s in ("left", "right")},
    **{f"{s}_elbow_joint": 0.6 for s in ("left", "right")},
    "left_shoulder_roll_joint": 0.2,
    "right_shoulder_roll_joint": -0.2,
}
"""Default standing pose (knees slightly bent), rad; joints not named are 0."""

IMU_SITE = "imu_in_pelvis"
PALM_SITES: dict[str, str] = {"left": "left_palm", "right": "right_palm"}
"""Palm sites of the vendor MJCF, one per hand."""
EE_SITES: dict[str, str] = {"left": "left_ee", "right": "right_ee"}
"""End-effector sites added by the model builder: the palm plus the hand's tool offset."""
FOOT_SITES: dict[str, str] = {"left": "left_foot", "right": "right_foot"}
ANCHOR_BODY = "pelvis"
TORSO_BODY = "torso_link"

TOOL_OFFSETS_M: dict[str, tuple[float, float, float]] = {
    "none": (0.0, 0.0, 0.0),
    "hook": (0.10, 0.0, -0.04),
    "pen_holder": (0.12, 0.0, 0.0),
    "eraser_holder": (0.09, 0.0, -0.02),
}
"""EE point of each hand tool in the palm frame (m). The tools are the paper's
3D-printed hand attachments; the offsets are nominal, measure your own prints."""


@dataclass(frozen=True)
class CollisionSet:
    """Which contacts the model computes.

    Training uses feet-floor and hands-objects only: the other robot geoms neither
    touch the floor nor each other, which keeps contact cost low and constant.
    """

    body_floor: bool = False
    """Let every robot collision geom (not only the feet) touch the floor."""
    self_collision: bool = False
    """Robot geoms collide with each other (parent-child pairs excluded)."""


@dataclass(frozen=True)
class G1Options:
    """Everything that varies between G1 models built by :func:`build_g1_spec`."""

    timestep_s: float = 0.005
    """Physics step: 200 Hz."""
    collision: CollisionSet = field(default_factory=CollisionSet)
    tools: tuple[str, str] = ("none", "none")
    """Tool on the (left, right) hand, keys of TOOL_OFFSETS_M."""
    visual: bool = False
    """Keep the visual meshes (for rendering); training models drop them."""
    floor_friction: float = 1.0
    foot_friction: float = 0.6
