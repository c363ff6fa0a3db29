"""Quality measures of a clip on the project's G1: what ``ceer-motions inspect`` prints."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ceer_envs.command import commands_from_clip
from ceer_envs.motion.balance import support_margin_m
from ceer_envs.motion.clip import MotionClip
from ceer_envs.motion.kinematics import G1Kinematics

STANCE_HEIGHT_M = 0.02
STANCE_MAX_VZ_M_S = 0.1
"""A foot is in stance while its lowest point is below STANCE_HEIGHT_M (penetrating frames
included) and it neither lands nor lifts off (|vertical speed| < STANCE_MAX_VZ_M_S)."""
JOINT_LIMIT_TOL_RAD = 1e-3

WORKSPACE_VOXEL_M = 0.1
WORKSPACE_BOX_M = ((-0.2, 0.8), (-0.7, 0.7), (-0.9, 0.7))
"""Hand workspace box in the root-heading frame (x forward, y left, z up from the pelvis)."""


@dataclass
class ClipQuality:
    name: str
    duration_s: float
    frames: int
    joint_limit_violations: int
    """(frame, joint) pairs outside the joint range by more than 1 mrad."""
    joint_limit_max_excess_rad: float
    foot_skating_cm_s: float
    """Mean horizontal speed of the feet while in stance."""
    ground_penetration_cm: float
    """Deepest point of any foot below the floor."""
    stance_fraction: float
    workspace_voxels: int
    """10 cm voxels of the hand workspace box that either hand visits."""
    zmp_outside_fraction: float
    """Share of the frames whose LIPM zero-moment point lies outside the support polygon of
    the feet in stance (``balance.support_margin_m``). On slow, quasi-static clips (reaching,
    squatting, slow steps) such frames are out of balance: the robot cannot follow them there
    without deviating. The LIPM leaves out angular momentum and vertical acceleration, and the
    retargeted clips' masses are the G1's, not the subject's, so on dynamic human clips
    (walking, jogging: 0.47-0.56 of the frames) it is only a rough guide."""
    zmp_margin_p5_cm: float
    """5th percentile of the ZMP's signed distance to the support polygon's edge (inside > 0)."""

    def as_dict(self) -> dict:
        return asdict(self)


def workspace_voxels(commands: np.ndarray) -> set[tuple[int, int, int]]:
    """Voxels of WORKSPACE_BOX_M visited by either hand. commands: (T, 16)."""
    pts = np.concatenate((commands[:, 4:7], commands[:, 10:13]))
    lo = np.array([b[0] for b in WORKSPACE_BOX_M])
    hi = np.array([b[1] for b in WORKSPACE_BOX_M])
    inside = np.all((pts >= lo) & (pts < hi), axis=1)
    idx = np.floor((pts[inside] - lo) / WORKSPACE_VOXEL_M).astype(int)
    return set(map(tuple, idx))


def workspace_box_voxels() -> int:
    return int(np.prod([round((b[1] - b[0]) / WORKSPACE_VOXEL_M) for b in WORKSPACE_BOX_M]))


def clip_quality(clip: MotionClip, kinematics: G1Kinematics | None = None) -> tuple[ClipQuality, set]:
    kin = kinematics or G1Kinematics.shared()
    clip = clip.in_joint_order()
    rng = kin.model.jnt_range[1:]
    below = rng[:, 0] - JOINT_LIMIT_TOL_RAD - clip.joint_pos
    above = clip.joint_pos - rng[:, 1] - JOINT_LIMIT_TOL_RAD
    excess = np.maximum(below, above)
    com_and_feet = kin.com_and_feet(clip)  # one forward-kinematics pass: feet heights and balance
    feet = com_and_feet[2]
    speeds, stance_frames = [], 0
    for side, low in feet.items():
        body = clip.body_index(f"{side}_ankle_roll_link")
        vel = np.gradient(clip.body_pos_w[:, body], 1.0 / clip.fps, axis=0)
        vel_xy = np.linalg.norm(vel[:, :2], axis=1)
        stance = (low < STANCE_HEIGHT_M) & (np.abs(vel[:, 2]) < STANCE_MAX_VZ_M_S)
        stance_frames += int(stance.sum())
        speeds.append(vel_xy[stance])
    stance_speed = np.concatenate(speeds)
    penetration = max(0.0, -min(float(low.min()) for low in feet.values()))
    voxels = workspace_voxels(commands_from_clip(clip, kin))
    margin = support_margin_m(clip, kin, stance_height_m=STANCE_HEIGHT_M, com_and_feet=com_and_feet)
    margin = margin[np.isfinite(margin)]
    q = ClipQuality(
        name=clip.name,
        duration_s=clip.duration_s,
        frames=clip.num_frames,
        joint_limit_violations=int(np.count_nonzero(excess > 0)),
        joint_limit_max_excess_rad=float(max(0.0, excess.max())),
        foot_skating_cm_s=float(100.0 * stance_speed.mean()) if len(stance_speed) else 0.0,
        ground_penetration_cm=100.0 * penetration,
        stance_fraction=stance_frames / (2 * clip.num_frames),
        workspace_voxels=len(voxels),
        zmp_outside_fraction=float(np.mean(margin < 0.0)) if len(margin) else 1.0,
        zmp_margin_p5_cm=float(100.0 * np.percentile(margin, 5)) if len(margin) else float("nan"),
    )
    return q, voxels
