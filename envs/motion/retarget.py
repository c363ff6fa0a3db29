"""Retargeting of human keypoint motion to the G1 by differential IK (mink).

1. Keypoints (T, J, 3), z up, metres, are resampled to 50 Hz, scaled by
   s = G1 leg length / the subject's leg length (hip-knee-ankle, median) and shifted
   in height so that the subject's standing ankle height is the G1's. Then the G1's
   proportions: each leg moves sideways so that the hips are the G1's hip width apart;
   the shoulders sit the G1's torso length from the hips and its shoulder width apart,
   the elbows and hands the G1's upper-arm and forearm (elbow to EE site) lengths along
   the subject's directions; the pelvis target is the G1's pelvis origin above the hips
   (13 cm above the hip joints, where a human's pelvis keypoint sits near hip height).
2. Foot contact clean-up on the targets: a foot is in stance while its ankle is low
   and slow; during each stance its target is pinned to the stance's mean x, y.
3. Every frame, from the previous solution: position tasks on pelvis, hips, knees,
   ankles, shoulders, elbows and both EE sites, an orientation task on the pelvis
   (heading from the hip line, a weak pull to upright), a weak pull to flat feet, a
   posture prior and the joint limits.
4. The joint trajectory is smoothed (3-frame moving average, removes IK chatter),
   and the root is lifted where a foot would go below the floor; stance feet are set
   on the floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import numpy as np

from ceer_envs import math_np
from ceer_envs.motion.clip import MotionClip
from ceer_envs.motion.kinematics import G1Kinematics
from ceer_robots.g1 import EE_SITES

FPS = 50.0
SIDES = ("left", "right")


@dataclass(frozen=True)
class Skeleton:
    """A human keypoint layout and which keypoint drives which G1 frame."""

    name: str
    joints: tuple[str, ...]
    pelvis: str
    hips: tuple[str, str]
    knees: tuple[str, str]
    ankles: tuple[str, str]
    shoulders: tuple[str, str]
    elbows: tuple[str, str]
    wrists: tuple[str, str]

    def index(self, name: str) -> int:
        return self.joints.index(name)


SMPLH = Skeleton(
    "smplh",
    ("Pelvis", "L_Hip", "L_Knee", "L_Ankle", "L_Toe", "R_Hip", "R_Knee", "R_Ankle", "R_Toe", "Torso", "Spine",
     "Chest", "Neck", "Head", "L_Thorax", "L_Shoulder", "L_Elbow", "L_Wrist", *(f"L_f{i}" for i in range(15)),
     "R_Thorax", "R_Shoulder", "R_Elbow", "R_Wrist", *(f"R_f{i}" for i in range(15))),
    "Pelvis", ("L_Hip", "R_Hip"), ("L_Knee", "R_Knee"), ("L_Ankle", "R_Ankle"), ("L_Shoulder", "R_Shoulder"),
    ("L_Elbow", "R_Elbow"), ("L_Wrist", "R_Wrist"),
)
"""SMPL-H body joints in model order (finger joints are not used)."""

LAFAN = Skeleton(
    "lafan",
    ("Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe", "RightUpLeg", "RightLeg", "RightFoot", "RightToe",
     "Spine", "Spine1", "Spine2", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
     "RightShoulder", "RightArm", "RightForeArm", "RightHand"),
    "Hips", ("LeftUpLeg", "RightUpLeg"), ("LeftLeg", "RightLeg"), ("LeftFoot", "RightFoot"),
    ("LeftArm", "RightArm"), ("LeftForeArm", "RightForeArm"), ("LeftHand", "RightHand"),
)

G1_FRAMES = {
    "hips": ("left_hip_roll_link", "right_hip_roll_link"),
    "knees": ("left_knee_link", "right_knee_link"),
    "ankles": ("left_ankle_roll_link", "right_ankle_roll_link"),
    "shoulders": ("left_shoulder_roll_link", "right_shoulder_roll_link"),
    "elbows": ("left_elbow_link", "right_elbow_link"),
}
FOOT_FLAT_COST = 0.5
TASK_COST = {"hips": 2.0, "knees": 3.0, "ankles": 20.0, "shoulders": 2.0, "elbows": 2.0, "wrists": 5.0}

STANCE_HEIGHT_ABOVE_LOWEST_M = 0.04
STANCE_SPEED_M_S = 0.3


@dataclass
class RetargetResult:
    clip: MotionClip
    scale: float
    keypoint_error_cm: float
    """Mean distance of the G1 frames to their scaled keypoint targets."""


def resample_keypoints(points: np.ndarray, fps_in: float, fps_out: float = FPS) -> np.ndarray:
    t_in = np.arange(points.shape[0]) / fps_in
    t_out = np.arange(int(np.floor(t_in[-1] * fps_out + 1e-9)) + 1) / fps_out
    flat = points.reshape(points.shape[0], -1)
    out = np.stack([np.interp(t_out, t_in, flat[:, k]) for k in range(flat.shape[1])], axis=1)
    return out.reshape((len(t_out),) + points.shape[1:])


def leg_length(points: np.ndarray, sk: Skeleton) -> float:
    total = 0.0
    for k in range(2):
        h, kn, a = (points[:, sk.index(getattr(sk, f)[k])] for f in ("hips", "knees", "ankles"))
        total += np.median(np.linalg.norm(kn - h, axis=1) + np.linalg.norm(a - kn, axis=1))
    return total / 2.0


def stance_masks(ankles: np.ndarray, dt: float) -> np.ndarray:
    """(T, 2) stance of each foot: ankle within 4 cm of its lowest height and slower than 0.3 m/s."""
    speed = np.linalg.norm(np.gradient(ankles, dt, axis=0), axis=-1)
    low = ankles[..., 2] < ankles[..., 2].min(axis=0) + STANCE_HEIGHT_ABOVE_LOWEST_M
    return low & (speed < STANCE_SPEED_M_S)


def pin_stance(targets: np.ndarray, stance: np.ndarray) -> np.ndarray:
    """Targets (T, 3) of one foot with x, y held at their mean over every stance segment."""
    out = targets.copy()
    t = 0
    while t < len(stance):
        if not stance[t]:
            t += 1
            continue
        end = t
        while end < len(stance) and stance[end]:
            end += 1
        out[t:end, 0:2] = targets[t:end, 0:2].mean(axis=0)
        t = end
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def _rescaled(v: np.ndarray, length_m: float) -> np.ndarray:
    """Vectors (T, 3) scaled by one factor so that their median length is ``length_m``."""
    return v * (length_m / max(float(np.median(np.linalg.norm(v, axis=-1))), 1e-9))


class Retargeter:
    def __init__(self, kinematics: G1Kinematics | None = None, iterations: int = 4) -> None:
        self.kin = kinematics or G1Kinematics.shared()
        self.model = self.kin.model
        self.iterations = iterations
        self.stand_q = self.model.key("stand").qpos.copy()
        fk = self.kin.forward(self.stand_q[None, :3], self.stand_q[None, 3:7], self.stand_q[None, 7:],
                              sites=(EE_SITES["left"], EE_SITES["right"]))
        names = self.kin.body_names
        p = fk["body_pos_w"][0]
        self.g1_ankle_height_m = float(np.mean([p[names.index(f"{s}_ankle_roll_link"), 2] for s in SIDES]))
        """Height of the ankle frames above the floor when the G1 stands."""
        self.g1_leg_m = float(np.mean([
            np.linalg.norm(p[names.index(f"{s}_knee_link")] - p[names.index(f"{s}_hip_roll_link")])
            + np.linalg.norm(p[names.index(f"{s}_ankle_roll_link")] - p[names.index(f"{s}_knee_link")])
            for s in SIDES]))
        site = {s: fk["site_pos_w"][EE_SITES[s]][0] for s in SIDES}
        at = {f"{s}_{b}": p[names.index(f"{s}_{b}_link")]
              for s in SIDES for b in ("hip_roll", "shoulder_roll", "elbow")}
        mid_hip = (at["left_hip_roll"] + at["right_hip_roll"]) / 2
        mid_shoulder = (at["left_shoulder_roll"] + at["right_shoulder_roll"]) / 2
        # the stand pose's pelvis is upright and faces +x: offsets in the pelvis frame = world offsets
        self.g1_pelvis_above_hips = p[names.index("pelvis")] - mid_hip
        """Pelvis origin minus the hip-roll frames' midpoint, pelvis frame (m)."""
        self.g1_hip_half_width_m = float(np.linalg.norm(at["left_hip_roll"] - at["right_hip_roll"]) / 2)
        self.g1_torso_m = float(np.linalg.norm(mid_shoulder - mid_hip))
        self.g1_shoulder_half_width_m = float(
            np.linalg.norm(at["left_shoulder_roll"] - at["right_shoulder_roll"]) / 2)
        self.g1_upper_arm_m = float(np.mean([np.linalg.norm(at[f"{s}_elbow"] - at[f"{s}_shoulder_roll"])
                                             for s in SIDES]))
        self.g1_foot_flat_quat = fk["body_quat_w"][0][names.index("left_ankle_roll_link")]
        """Orientation of a flat foot's ankle-roll frame at heading 0 (the stand pose's)."""
        self.g1_forearm_m = float(np.mean([np.linalg.norm(site[s] - at[f"{s}_elbow"]) for s in SIDES]))
        """Elbow frame to EE site (m): a human wrist keypoint drives the EE site."""

    def retarget(self, points: np.ndarray, fps: float, skeleton: Skeleton, name: str = "") -> RetargetResult:
        """Retarget keypoints (T, J, 3) in metres with z up."""
        pts = resample_keypoints(np.asarray(points, dtype=float), fps)
        sk = skeleton
        scale = self.g1_leg_m / leg_length(pts, sk)
        pts = pts * scale
        ankles = pts[:, [sk.index(a) for a in sk.ankles]]
        # the subject's standing ankle height (5th percentile of the lower ankle) -> the G1's
        pts[..., 2] += self.g1_ankle_height_m - float(np.percentile(ankles[..., 2].min(axis=1), 5))
        dt = 1.0 / FPS
        ankles = pts[:, [sk.index(a) for a in sk.ankles]]
        stance = stance_masks(ankles, dt)
        targets = self.proportioned_targets(pts, sk)
        for k in range(2):
            targets[("ankles", k)] = pin_stance(targets[("ankles", k)], stance[:, k])
        hip_line = targets[("hips", 0)] - targets[("hips", 1)]
        yaw = np.unwrap(np.arctan2(hip_line[:, 1], hip_line[:, 0]) - np.pi / 2)
        q = self._solve(targets, yaw)
        q = self._smooth_and_ground(q, stance)
        clip = self.kin.clip_from_root_and_joints(FPS, q[:, :3], q[:, 3:7], q[:, 7:], name=name)
        return RetargetResult(clip, scale, self._keypoint_error_cm(clip, targets))

    def proportioned_targets(self, pts: np.ndarray, sk: Skeleton) -> dict:
        """Targets of the G1 frames from scaled keypoints (T, J, 3), in the G1's proportions
        (module docstring, step 1). Keys: ``"pelvis"`` and ``(group, side)``."""
        at = lambda name: pts[:, sk.index(name)]  # noqa: E731
        hips = [at(h) for h in sk.hips]
        mid_hip = (hips[0] + hips[1]) / 2
        lateral = _unit(hips[0] - hips[1])  # towards the left hip
        up = np.broadcast_to([0.0, 0.0, 1.0], lateral.shape)
        forward = _unit(np.cross(lateral, up))
        upright = np.stack([forward, lateral, np.cross(forward, lateral)], axis=-1)  # columns: pelvis x, y, z
        targets = {"pelvis": mid_hip + upright @ self.g1_pelvis_above_hips}
        for k, side in enumerate((1.0, -1.0)):
            shift = mid_hip + side * self.g1_hip_half_width_m * lateral - hips[k]
            for group in ("hips", "knees", "ankles"):
                targets[(group, k)] = at(getattr(sk, group)[k]) + shift
        shoulders = [at(s) for s in sk.shoulders]
        mid_shoulder = (shoulders[0] + shoulders[1]) / 2
        mid_shoulder_g1 = mid_hip + _rescaled(mid_shoulder - mid_hip, self.g1_torso_m)
        across = _unit(shoulders[0] - shoulders[1])
        for k, side in enumerate((1.0, -1.0)):
            shoulder = mid_shoulder_g1 + side * self.g1_shoulder_half_width_m * across
            elbow = shoulder + _rescaled(at(sk.elbows[k]) - shoulders[k], self.g1_upper_arm_m)
            hand = elbow + _rescaled(at(sk.wrists[k]) - at(sk.elbows[k]), self.g1_forearm_m)
            targets[("shoulders", k)], targets[("elbows", k)], targets[("wrists", k)] = shoulder, elbow, hand
        return targets

    def _frame_tasks(self):
        tasks = {"pelvis": mink.FrameTask("pelvis", "body", position_cost=2.0, orientation_cost=[0.3, 0.3, 2.0],
                                          lm_damping=1.0)}
        for group, frames in G1_FRAMES.items():
            for k, frame in enumerate(frames):
                # feet: a weak pull to flat (roll, pitch), heading free
                rot_cost = [FOOT_FLAT_COST, FOOT_FLAT_COST, 0.0] if group == "ankles" else 0.0
                tasks[(group, k)] = mink.FrameTask(frame, "body", position_cost=TASK_COST[group],
                                                   orientation_cost=rot_cost, lm_damping=1.0)
        for k, side in enumerate(SIDES):
            tasks[("wrists", k)] = mink.FrameTask(EE_SITES[side], "site", position_cost=TASK_COST["wrists"],
                                                  orientation_cost=0.0, lm_damping=1.0)
        posture = mink.PostureTask(self.model, cost=0.05)
        posture.set_target(self.stand_q)
        return tasks, posture

    def _solve(self, targets: dict, yaw: np.ndarray) -> np.ndarray:
        cfg = mink.Configuration(self.model)
        q0 = self.stand_q.copy()
        q0[0:3] = targets["pelvis"][0]
        q0[3:7] = math_np.quat_from_yaw(yaw[0])
        cfg.update(q0)
        tasks, posture = self._frame_tasks()
        limits = [mink.ConfigurationLimit(self.model)]
        out = np.empty((len(yaw), self.model.nq))
        for t in range(len(yaw)):
            heading = math_np.quat_from_yaw(yaw[t])
            for key, task in tasks.items():  # pelvis upright, feet flat, at the heading of the hip line
                if key == "pelvis":
                    rot = mink.SO3(heading)
                elif key[0] == "ankles":
                    rot = mink.SO3(math_np.quat_mul(heading, self.g1_foot_flat_quat))
                else:
                    rot = mink.SO3.identity()
                task.set_target(mink.SE3.from_rotation_and_translation(rot, targets[key][t]))
            for _ in range(self.iterations * (10 if t == 0 else 1)):
                vel = mink.solve_ik(cfg, [*tasks.values(), posture], dt := 1.0 / FPS, "daqp", damping=0.1,
                                    limits=limits)
                cfg.integrate_inplace(vel, dt)
            out[t] = cfg.q
        return out

    def _smooth_and_ground(self, q: np.ndarray, stance: np.ndarray) -> np.ndarray:
        q = q.copy()
        if len(q) >= 3:
            q[1:-1, 7:] = (q[:-2, 7:] + q[1:-1, 7:] + q[2:, 7:]) / 3.0
            q[1:-1, 0:3] = (q[:-2, 0:3] + q[1:-1, 0:3] + q[2:, 0:3]) / 3.0
        lo, hi = self.model.jnt_range[1:, 0], self.model.jnt_range[1:, 1]
        q[:, 7:] = np.clip(q[:, 7:], lo, hi)
        q[:, 3:7] = math_np.normalize(q[:, 3:7])
        probe = self.kin.clip_from_root_and_joints(FPS, q[:, :3], q[:, 3:7], q[:, 7:])
        low = self.kin.lowest_foot_point(probe)
        low = np.stack([low["left"], low["right"]], axis=1)
        stance_low = np.where(stance, low, np.inf).min(axis=1)
        shift = np.where(np.isfinite(stance_low), -stance_low, 0.0)  # stance feet on the floor
        shift = np.maximum(shift, -low.min(axis=1))  # and no foot below it
        q[:, 2] += shift
        return q

    def _keypoint_error_cm(self, clip: MotionClip, targets: dict) -> float:
        names = clip.body_names
        errs = [np.linalg.norm(clip.body_pos_w[:, names.index(G1_FRAMES[g][k])] - targets[(g, k)], axis=1)
                for g in G1_FRAMES for k in range(2)]
        return float(100.0 * np.mean(errs))
