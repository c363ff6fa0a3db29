"""Procedural whole-body motions that cover the EE workspace, solved by differential IK (mink).

A clip is a seeded sequence of segments, each a minimum-jerk move of IK targets
followed by a hold:

* ``reach``: new hand targets from one of the workspace regions of the paper's tasks
  (surfaces of 0.5-0.7 m, a whiteboard at chest height, objects near the floor,
  two-hand symmetric holds, rest), with a pelvis height that lets the robot squat or
  bend at the waist for low targets;
* ``step``: one foot moves to a new planted pose (the pelvis shifts over the stance
  foot first);
* ``turn``: two steps that rotate both feet about the pelvis;
* ``stoop`` (only with ``stoop_weight > 0``, ``ceer-motions generate --stoops``; off by
  default): a fast pick-from-the-floor bend of ``STOOP``'s ranges (pelvis down to about
  0.5 m and pitched about 1 rad forward, so the hips flex past -2 rad, both hands near the
  floor in front of the feet), a hold, and a stand back up with the hands at a carry.

Balance (``balanced=True``, ``ceer-motions generate --balanced``; off by default): every
frame's zero-moment point (ZMP) is planned on the support centre of the planted feet
(between them in double support, on the stance foot while the other swings, steps in the
three phases of ``BALANCED_STEP_PHASES``), and the centre of mass (CoM) follows the linear
inverted pendulum's path for it (``balance.lipm_com_from_zmp``) by moving the pelvis. So a
reach moves the hips back, and a step moves the CoM before the foot lifts. Unbalanced clips'
ZMP leaves the support polygon in 7-30 % of the frames (``ceer-motions inspect``), balanced
ones' in under 3 %. The shipped teacher trains on unbalanced clips (the default).

Every 20 ms frame runs a few IK iterations from the previous solution with the feet
as high-weight frame tasks (planted), the pelvis (which carries the CoM when balanced),
both EE sites, a posture prior and the joint limits; the clip records the solved
configuration with our forward kinematics, so it is kinematically exact whatever the
targets' reachability.
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from ceer_envs import math_np
from ceer_envs.motion.balance import lipm_com_from_zmp
from ceer_envs.motion.clip import MotionClip
from ceer_envs.motion.kinematics import G1Kinematics
from ceer_robots.g1 import EE_SITES

FPS = 50.0
FEET = {"left": "left_ankle_roll_link", "right": "right_ankle_roll_link"}

REGIONS: dict[str, dict] = {
    # hand targets: x forward / y outward (per hand) in the pelvis heading frame, z in the world
    "table": {"x": (0.25, 0.50), "y": (0.05, 0.40), "z": (0.55, 0.95)},
    "whiteboard": {"x": (0.30, 0.50), "y": (-0.05, 0.35), "z": (0.85, 1.25)},
    "floor": {"x": (0.20, 0.45), "y": (0.05, 0.35), "z": (0.10, 0.40)},
    "hold": {"x": (0.25, 0.45), "y": (0.12, 0.25), "z": (0.60, 1.00)},
    "rest": {"x": (0.05, 0.25), "y": (0.15, 0.30), "z": (0.55, 0.85)},
}
SEGMENT_WEIGHTS = {"reach": 0.7, "step": 0.15, "turn": 0.15}
"""The segment kinds' probabilities; ``stoop_weight`` adds ``stoop`` (the others scale down)."""
TASK_SEGMENT_WEIGHTS = {"stand_reach": 0.3, "wipe": 0.25, "write": 0.25, "hold_squat": 0.2}
"""``ceer-motions generate --tasks``: clips of the manipulation tasks the student is judged on and
the library does not train on: standing reaches (no squat), one hand wiping a table surface, one
hand writing strokes on a whiteboard, and two-hand holds taken down into a squat and back up."""
WIPE = {"x": (0.30, 0.45), "y": (0.10, 0.30), "z": (0.70, 0.85), "amp": (0.08, 0.15), "cycles": (3, 6),
        "half_s": (0.4, 0.6)}
"""A wipe: back and forth along x or y on a table top at standing height (m, s)."""
WRITE = {"x": (0.35, 0.45), "y": (0.05, 0.30), "z": (0.95, 1.20), "stroke_m": 0.06, "strokes": (5, 9),
         "stroke_s": (0.25, 0.45)}
"""Writing: strokes of up to ``stroke_m`` in the plane of a whiteboard at chest height (m, s)."""
STOOP: dict[str, tuple[float, float]] = {
    # the bottom of a two-hand pick from the floor, from the human box pick-ups in the library
    # (OMOMO / holosoma ``sub3_largebox_*``: pelvis at 0.48-0.57 m pitched 0.9-1.2 rad, hips at
    # -2.0 to -2.2 rad, hands 0.3-0.4 m before the pelvis at 0.16-0.26 m)
    "pelvis_z": (0.48, 0.60),
    "pelvis_pitch": (0.85, 1.2),
    "pelvis_back": (0.0, 0.05),  # m behind the feet's middle
    "hand_x": (0.28, 0.45),
    "hand_y": (0.10, 0.22),
    "hand_z": (0.14, 0.32),
    "down_s": (0.5, 1.3),
    "hold_s": (0.2, 1.0),
    "up_s": (0.6, 1.4),
}
STOOPS_CLI_WEIGHT = 0.35
"""``ceer-motions generate --stoops``: the ``stoop`` segments' probability (40 s of seed 7 then
spend 5.5 s with the hips flexed past -1.6 rad, down to -2.2 rad with the pelvis at 0.50 m)."""
IK_GAIN = 0.5
HAND_LM_DAMPING = 1.0
IK_DAMPING = 0.1
GENERATOR_VERSION = 2
"""Stored in every clip (``extras["generator_version"]``); ``ceer-motions generate`` remakes
cached clips of another version. 2: joint speeds capped at ``JOINT_SPEED_MAX_RAD_S``."""
STEP_LIFT_M = 0.06
BALANCED_PELVIS_XY_COST = 20.0
"""Pelvis xy weight when balanced (2 otherwise): the pelvis carries the CoM correction, above
the hands' (8) so reaching arms move the hips back, below the feet's (200)."""
BALANCED_STEP_PHASES = (0.25, 0.75)
"""A balanced step's fractions: the ZMP moves onto the stance foot over [0, a], the swing foot
lifts, moves and lands over [a, b], the ZMP moves back between the feet over [b, 1]."""
JOINT_SPEED_MAX_RAD_S = 6.0
"""Cap on every joint's speed in a clip: without it the IK can jump between neighbouring
solutions within a frame or two (hip pitch 0.4 -> -0.5 rad in 0.1 s, the pelvis at 3.6 m/s)."""


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile on [0, 1]: 10 s^3 - 15 s^4 + 6 s^5."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass
class _Targets:
    pelvis_xy: np.ndarray
    pelvis_z: float
    pelvis_yaw: float
    pelvis_pitch: float
    hands_h: np.ndarray  # (2, 3): x, y in the pelvis heading frame, z in the world
    feet: dict  # side -> (xy (2,), yaw)

    def copy(self) -> _Targets:
        return _Targets(self.pelvis_xy.copy(), self.pelvis_z, self.pelvis_yaw, self.pelvis_pitch,
                        self.hands_h.copy(), {k: (v[0].copy(), v[1]) for k, v in self.feet.items()})


@dataclass
class _FramePlan:
    targets: _Targets
    swing: str | None
    lift: float
    pelvis_xy: np.ndarray  # the pelvis target, world xy (unbalanced clips)
    zmp_xy: np.ndarray  # the planned ZMP, world xy (balanced clips)


class ProceduralGenerator:
    """Seeded generator of procedural clips on the project's G1."""

    def __init__(self, kinematics: G1Kinematics | None = None, ik_iterations: int = 3,
                 balanced: bool = False, stoop_weight: float = 0.0, tasks: bool = False) -> None:
        if not 0.0 <= stoop_weight < 1.0:
            raise ValueError(f"stoop_weight: expected a probability in [0, 1), got {stoop_weight}")
        if tasks and stoop_weight > 0:
            raise ValueError("tasks: the task segments (TASK_SEGMENT_WEIGHTS) take no stoops")
        self.stoop_weight = float(stoop_weight)
        """The ``stoop`` segments' probability; stored in each clip as ``extras["stoop_weight"]``."""
        self.tasks = bool(tasks)
        """Task segments (``TASK_SEGMENT_WEIGHTS``) instead of the library's; stored as ``extras["tasks"]``."""
        weights = {k: (1.0 - self.stoop_weight) * w for k, w in SEGMENT_WEIGHTS.items()}
        if self.stoop_weight > 0:
            weights["stoop"] = self.stoop_weight
        self.segment_weights = dict(TASK_SEGMENT_WEIGHTS) if self.tasks else weights
        self.balanced = balanced
        """Hold the CoM on the LIPM path of a planned ZMP (module docstring); stored in each
        clip as ``extras["balanced"]``."""
        self.kin = kinematics or G1Kinematics.shared()
        self.model = self.kin.model
        self.ik_iterations = ik_iterations
        self.stand_q = self.model.key("stand").qpos.copy()
        self.joint_range = self.model.jnt_range[1:]
        self.foot_center_b = self.kin.foot_support_center_b()
        d = mujoco.MjData(self.model)
        d.qpos[:] = self.stand_q
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        self.com_height_m = float(d.subtree_com[1][2])
        """The LIPM's height: the CoM's in the stand pose (steps happen standing, at pelvis >= 0.7 m)."""

    # ------------------------------------------------------------------ IK setup
    def _new_solver(self):
        cfg = mink.Configuration(self.model)
        cfg.update(self.stand_q)
        pelvis_xy_cost = BALANCED_PELVIS_XY_COST if self.balanced else 2.0
        tasks = {
            "pelvis": mink.FrameTask("pelvis", "body", position_cost=[pelvis_xy_cost, pelvis_xy_cost, 20.0],
                                     orientation_cost=5.0, gain=IK_GAIN),
            "left_foot": mink.FrameTask(FEET["left"], "body", position_cost=200.0, orientation_cost=100.0,
                                        gain=IK_GAIN),
            "right_foot": mink.FrameTask(FEET["right"], "body", position_cost=200.0, orientation_cost=100.0,
                                         gain=IK_GAIN),
            # Levenberg-Marquardt damping on the hands: unreachable targets otherwise make the
            # solution chatter between neighbouring configurations (100 rad/s joint spikes)
            "left_hand": mink.FrameTask(EE_SITES["left"], "site", position_cost=8.0, orientation_cost=0.05,
                                        gain=IK_GAIN, lm_damping=HAND_LM_DAMPING),
            "right_hand": mink.FrameTask(EE_SITES["right"], "site", position_cost=8.0, orientation_cost=0.05,
                                         gain=IK_GAIN, lm_damping=HAND_LM_DAMPING),
        }
        posture_cost = np.full(self.model.nv, 0.05)
        posture_cost[:6] = 0.0
        posture_cost[6 + 12] = 1.0  # waist yaw: keep the torso facing the heading
        posture_cost[6 + 13] = 1.0  # waist roll
        tasks["posture"] = mink.PostureTask(self.model, cost=posture_cost)
        tasks["posture"].set_target(self.stand_q)
        for t in tasks.values():
            if isinstance(t, mink.FrameTask):
                t.set_target_from_configuration(cfg)
        hand_rot = {side: cfg.get_transform_frame_to_world(EE_SITES[side], "site").rotation() for side in EE_SITES}
        return cfg, tasks, hand_rot

    def _initial_targets(self, cfg) -> _Targets:
        feet = {}
        for side, body in FEET.items():
            tf = cfg.get_transform_frame_to_world(body, "body")
            feet[side] = (tf.translation()[:2].copy(), 0.0)
        hands = np.array([cfg.get_transform_frame_to_world(EE_SITES[s], "site").translation() for s in ("left",
                                                                                                       "right")])
        pelvis = cfg.get_transform_frame_to_world("pelvis", "body").translation()
        hands[:, :2] -= pelvis[:2]
        return _Targets(pelvis[:2].copy(), float(pelvis[2]), 0.0, 0.0, hands, feet)

    # ----------------------------------------------------------- target sampling
    def _sample_reach(self, rng: np.random.Generator, cur: _Targets, regions: tuple[str, ...] | None = None
                      ) -> _Targets:
        """New hand targets in a region (default: any, by the library's shares; ``regions``: one of
        these, uniformly) and the pelvis pose that goes with them."""
        new = cur.copy()
        region = rng.choice(list(REGIONS), p=[0.25, 0.2, 0.2, 0.2, 0.15]) if regions is None else rng.choice(regions)
        r = REGIONS[region]
        x, z = rng.uniform(*r["x"]), rng.uniform(*r["z"])
        hands = np.empty((2, 3))
        for k, sign in enumerate((1.0, -1.0)):
            if region == "hold":  # symmetric two-hand hold
                hands[k] = (x, sign * rng.uniform(*r["y"]) if k == 0 else -hands[0, 1], z)
            else:
                hands[k] = (rng.uniform(*r["x"]), sign * rng.uniform(*r["y"]), rng.uniform(*r["z"]))
        if region in ("whiteboard", "floor", "table") and rng.random() < 0.5:
            # one hand works, the other goes to rest
            rest = REGIONS["rest"]
            k = int(rng.integers(2))
            hands[k] = (rng.uniform(*rest["x"]), (1.0 if k == 0 else -1.0) * rng.uniform(*rest["y"]),
                        rng.uniform(*rest["z"]))
        new.hands_h = hands
        low = hands[:, 2].min()
        # squat for low targets: pelvis from 0.76 m down to 0.45 m
        new.pelvis_z = float(np.clip(0.76 - 0.9 * max(0.0, 0.6 - low) + rng.normal(0, 0.02), 0.45, 0.78))
        new.pelvis_pitch = float(rng.uniform(-0.05, 0.25) if low < 0.5 else rng.uniform(-0.05, 0.1))
        new.pelvis_yaw = cur.pelvis_yaw + float(rng.uniform(-0.2, 0.2))
        return new

    def _standing(self, rng: np.random.Generator, cur: _Targets, worker: int) -> _Targets:
        """``cur`` standing up straight with the hand other than ``worker`` at rest."""
        new = cur.copy()
        rest, other = REGIONS["rest"], 1 - worker
        new.hands_h[other] = (rng.uniform(*rest["x"]), (1.0 if other == 0 else -1.0) * rng.uniform(*rest["y"]),
                              rng.uniform(*rest["z"]))
        new.pelvis_z, new.pelvis_pitch = float(rng.uniform(0.73, 0.77)), float(rng.uniform(-0.02, 0.08))
        return new

    def _sample_strokes(self, rng: np.random.Generator, cur: _Targets, kind: str) -> list[tuple[_Targets, float]]:
        """A wipe or writing: (targets, seconds to reach them) from the approach to the last stroke;
        one hand works, the other rests."""
        k = int(rng.integers(2))
        side = 1.0 if k == 0 else -1.0
        start = self._standing(rng, cur, k)
        spec = WIPE if kind == "wipe" else WRITE
        p0 = np.array([rng.uniform(*spec["x"]), side * rng.uniform(*spec["y"]), rng.uniform(*spec["z"])])
        start.hands_h[k] = p0
        moves = [(start, float(rng.uniform(1.0, 1.8)))]
        if kind == "wipe":
            axis, amp = int(rng.integers(2)), float(rng.uniform(*WIPE["amp"]))
            for i in range(2 * int(rng.integers(WIPE["cycles"][0], WIPE["cycles"][1] + 1))):
                t = start.copy()
                t.hands_h[k, axis] += amp * (1.0 if i % 2 == 0 else -1.0)
                moves.append((t, float(rng.uniform(*WIPE["half_s"]))))
        else:
            for _ in range(int(rng.integers(WRITE["strokes"][0], WRITE["strokes"][1] + 1))):
                t = start.copy()
                t.hands_h[k, 1:3] += rng.uniform(-WRITE["stroke_m"], WRITE["stroke_m"], 2)  # in the board's plane
                moves.append((t, float(rng.uniform(*WRITE["stroke_s"]))))
        return moves

    def _sample_hold_squat(self, rng: np.random.Generator, cur: _Targets) -> tuple[_Targets, _Targets]:
        """A two-hand hold standing, and the same hold carried down into a squat."""
        up = self._sample_reach(rng, cur, regions=("hold",))
        up.pelvis_z, up.pelvis_pitch = float(rng.uniform(0.73, 0.77)), 0.0
        down = up.copy()
        down.pelvis_z = float(rng.uniform(0.55, 0.65))
        down.pelvis_pitch = float(rng.uniform(0.0, 0.15))
        down.hands_h[:, 2] -= (up.pelvis_z - down.pelvis_z) * float(rng.uniform(0.5, 1.0))
        return up, down

    def _sample_stoop(self, rng: np.random.Generator, cur: _Targets) -> tuple[_Targets, _Targets]:
        """The bottom of a pick from the floor and the carry pose after it (``STOOP``)."""
        low = cur.copy()
        heading = math_np.quat_from_yaw(np.array(cur.pelvis_yaw))
        back = math_np.quat_rotate(heading, np.array([rng.uniform(*STOOP["pelvis_back"]), 0.0, 0.0]))[:2]
        low.pelvis_xy = self._feet_mid(cur) - back
        low.pelvis_z = float(rng.uniform(*STOOP["pelvis_z"]))
        low.pelvis_pitch = float(rng.uniform(*STOOP["pelvis_pitch"]))
        x, y = rng.uniform(*STOOP["hand_x"]), rng.uniform(*STOOP["hand_y"])
        for k, sign in enumerate((1.0, -1.0)):  # about symmetric, as around a box
            low.hands_h[k] = (x + rng.normal(0, 0.02), sign * (y + rng.normal(0, 0.02)), rng.uniform(*STOOP["hand_z"]))
        up = low.copy()
        up.pelvis_xy = self._feet_mid(cur)
        hold = REGIONS["hold"]
        x, y, z = (rng.uniform(*hold[a]) for a in ("x", "y", "z"))
        up.hands_h = np.array([(x, y, z), (x, -y, z)])
        up.pelvis_z = float(rng.uniform(0.72, 0.78))
        up.pelvis_pitch = float(rng.uniform(-0.05, 0.1))
        return low, up

    def _feet_mid(self, t: _Targets) -> np.ndarray:
        return 0.5 * (t.feet["left"][0] + t.feet["right"][0])

    def _sample_steps(self, rng: np.random.Generator, cur: _Targets, turn: bool) -> list[tuple[str, _Targets]]:
        """One step, or two turning steps; each entry is (swing side, targets after the step)."""
        out = []
        t = cur.copy()
        yaw_total = float(rng.uniform(0.3, 0.8) * rng.choice([-1, 1])) if turn else 0.0
        shift = np.zeros(2) if turn else rng.uniform([-0.15, -0.12], [0.2, 0.12])
        center = self._feet_mid(t) + math_np.quat_rotate(math_np.quat_from_yaw(t.pelvis_yaw),
                                                         np.array([*shift, 0.0]))[:2]
        new_yaw = t.pelvis_yaw + yaw_total
        first = ("left", "right") if (yaw_total > 0 or (not turn and shift[1] > 0)) else ("right", "left")
        for side in first if turn or rng.random() < 0.5 else first[:1]:
            t = t.copy()
            offset = np.array([0.0, 0.11 if side == "left" else -0.11, 0.0])
            xy = center + math_np.quat_rotate(math_np.quat_from_yaw(new_yaw), offset)[:2]
            t.feet[side] = (xy, new_yaw)
            t.pelvis_yaw = 0.5 * (t.feet["left"][1] + t.feet["right"][1])
            t.pelvis_xy = self._feet_mid(t)
            out.append((side, t))
        return out

    # ------------------------------------------------------------------ solving
    def _set_targets(self, tasks, hand_rot, t: _Targets, swing: str | None, lift: float,
                     pelvis_xy: np.ndarray) -> None:
        heading = math_np.quat_from_yaw(np.array(t.pelvis_yaw))
        pitch_q = math_np.rotvec_to_quat(np.array([0.0, t.pelvis_pitch, 0.0]))
        pelvis_q = math_np.quat_mul(heading, pitch_q)
        tasks["pelvis"].set_target(mink.SE3.from_rotation_and_translation(
            mink.SO3(pelvis_q), np.array([*pelvis_xy, t.pelvis_z])))
        for side in ("left", "right"):
            xy, yaw = t.feet[side]
            z = self._foot_z + (lift if side == swing else 0.0)
            tasks[f"{side}_foot"].set_target(mink.SE3.from_rotation_and_translation(
                mink.SO3(math_np.quat_from_yaw(np.array(yaw))), np.array([*xy, z])))
        for k, side in enumerate(("left", "right")):
            rel = np.array([t.hands_h[k, 0], t.hands_h[k, 1], 0.0])
            pos = np.array([*(pelvis_xy + math_np.quat_rotate(heading, rel)[:2]), t.hands_h[k, 2]])
            rot = mink.SO3(math_np.quat_mul(heading, hand_rot[side].wxyz))
            tasks[f"{side}_hand"].set_target(mink.SE3.from_rotation_and_translation(rot, pos))

    def _solve(self, cfg, tasks, limits, com_goal_xy: np.ndarray | None = None) -> np.ndarray:
        """A few IK iterations; with ``com_goal_xy`` each first moves the pelvis target by the
        CoM's error (a translation of the pelvis shifts the CoM by about as much and keeps the
        posture; mink's CoM task instead straightened a knee to its limit in 28 % of the frames)."""
        for _ in range(self.ik_iterations):
            if com_goal_xy is not None:
                mujoco.mj_comPos(self.model, cfg.data)
                err = com_goal_xy - cfg.data.subtree_com[1][:2]
                target = tasks["pelvis"].transform_target_to_world
                now = cfg.get_transform_frame_to_world("pelvis", "body").translation()
                tasks["pelvis"].set_target(mink.SE3.from_rotation_and_translation(
                    target.rotation(), np.array([*(now[:2] + err), target.translation()[2]])))
            vel = mink.solve_ik(cfg, list(tasks.values()), 1.0 / FPS, "daqp", damping=IK_DAMPING, limits=limits)
            cfg.integrate_inplace(vel, 1.0 / FPS)
        return cfg.q.copy()

    def _plan(self, rng: np.random.Generator, cur: _Targets, duration_s: float) -> list[_FramePlan]:
        """Every frame's targets and planned ZMP, without IK (the rng draws fix the timing)."""
        plan: list[_FramePlan] = []

        def move(start: _Targets, end: _Targets, seconds: float, swing: str | None = None) -> None:
            n = max(2, int(round(seconds * FPS)))
            for i in range(1, n + 1):
                s = i / n
                t = _blend(start, end, float(min_jerk(np.array(s))))
                if swing is None:
                    plan.append(_FramePlan(t, None, 0.0, t.pelvis_xy.copy(), self._support_mid(t)))
                    continue
                other = "right" if swing == "left" else "left"
                a, b = BALANCED_STEP_PHASES if self.balanced else (0.2, 0.8)
                # the swing foot moves only in the middle of the step
                sf = float(min_jerk(np.array((s - a) / (b - a))))
                (x0, y0), (x1, y1) = start.feet[swing], end.feet[swing]
                t.feet[swing] = ((1 - sf) * x0 + sf * x1, (1 - sf) * y0 + sf * y1)
                t.feet[other] = start.feet[other]
                if self.balanced:  # weight onto the stance foot, swing, weight back
                    lift = STEP_LIFT_M * float(np.sin(np.pi * sf)) if a < s < b else 0.0
                    on_stance = float(min_jerk(np.array(s / a)) if s <= a else min_jerk(np.array((1 - s) / (1 - b))))
                    zmp = (1 - on_stance) * self._support_mid(t) + on_stance * self._support_center(t, other)
                    plan.append(_FramePlan(t, swing, lift, t.pelvis_xy.copy(), zmp))
                else:  # the pelvis shifts over the stance foot while the other foot swings
                    lift = STEP_LIFT_M * float(np.sin(np.pi * s))
                    shift = float(np.sin(np.pi * min(1.0, 1.4 * s))) * 0.8
                    pelvis_xy = (1 - shift) * t.pelvis_xy + shift * t.feet[other][0]
                    plan.append(_FramePlan(t, swing, lift, pelvis_xy, self._support_mid(t)))

        # settle on the initial pose
        for _ in range(5):
            plan.append(_FramePlan(cur.copy(), None, 0.0, cur.pelvis_xy.copy(), self._support_mid(cur)))
        while len(plan) / FPS < duration_s:
            kind = rng.choice(list(self.segment_weights), p=list(self.segment_weights.values()))
            if kind == "stoop":
                low, up = self._sample_stoop(rng, cur)
                move(cur, low, float(rng.uniform(*STOOP["down_s"])))
                move(low, low, float(rng.uniform(*STOOP["hold_s"])))
                move(low, up, float(rng.uniform(*STOOP["up_s"])))
                cur = up
                move(cur, cur, float(rng.uniform(0.2, 0.8)))
            elif kind == "stand_reach":
                nxt = self._sample_reach(rng, cur, regions=("table", "whiteboard", "hold", "rest"))
                nxt.pelvis_z, nxt.pelvis_pitch = max(nxt.pelvis_z, 0.72), min(nxt.pelvis_pitch, 0.08)
                move(cur, nxt, float(rng.uniform(1.0, 2.0)))
                cur = nxt
                move(cur, cur, float(rng.uniform(0.5, 1.2)))
            elif kind in ("wipe", "write"):
                for nxt, seconds in self._sample_strokes(rng, cur, kind):
                    move(cur, nxt, seconds)
                    cur = nxt
                move(cur, cur, float(rng.uniform(0.3, 0.8)))
            elif kind == "hold_squat":
                up, down = self._sample_hold_squat(rng, cur)
                move(cur, up, float(rng.uniform(1.2, 2.0)))
                move(up, down, float(rng.uniform(1.2, 2.0)))
                move(down, down, float(rng.uniform(0.8, 1.5)))
                move(down, up, float(rng.uniform(1.2, 2.0)))
                cur = up
            elif kind == "reach":
                nxt = self._sample_reach(rng, cur)
                move(cur, nxt, float(rng.uniform(1.0, 2.5)))
                hold = cur = nxt
                move(hold, hold, float(rng.uniform(0.2, 1.2)))
            else:
                for side, nxt in self._sample_steps(rng, cur, turn=(kind == "turn")):
                    nxt.hands_h = cur.hands_h.copy()
                    nxt.pelvis_z = max(cur.pelvis_z, 0.70)
                    nxt.pelvis_pitch = 0.0
                    move(cur, nxt, float(rng.uniform(0.8, 1.2)), swing=side)
                    cur = nxt
        return plan

    def _support_center(self, t: _Targets, side: str) -> np.ndarray:
        xy, yaw = t.feet[side]
        c, s = np.cos(yaw), np.sin(yaw)
        (fx, fy) = self.foot_center_b
        return np.array([xy[0] + c * fx - s * fy, xy[1] + s * fx + c * fy])

    def _support_mid(self, t: _Targets) -> np.ndarray:
        return 0.5 * (self._support_center(t, "left") + self._support_center(t, "right"))

    def generate(self, duration_s: float, seed: int, name: str | None = None) -> MotionClip:
        """One clip of about ``duration_s`` seconds (whole segments), reproducible by ``seed``.

        Two passes: the seeded targets of every frame (with, when balanced, the planned ZMP:
        on the support centre of the planted feet, moving onto the stance foot before a step
        lifts the other), then IK frame by frame (when balanced, with the CoM held on the LIPM
        path of that ZMP)."""
        rng = np.random.default_rng(seed)
        cfg, tasks, hand_rot = self._new_solver()
        # each of the frame's IK iterations integrates one frame period: split the cap between them
        per_iteration = JOINT_SPEED_MAX_RAD_S / self.ik_iterations
        hinges = [self.model.joint(j).name for j in range(self.model.njnt)
                  if self.model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
        limits = [mink.ConfigurationLimit(self.model),
                  mink.VelocityLimit(self.model, {name: per_iteration for name in hinges})]
        self._foot_z = float(cfg.get_transform_frame_to_world(FEET["left"], "body").translation()[2])
        plan = self._plan(rng, self._initial_targets(cfg), duration_s)
        frames = []
        if self.balanced:
            com_xy = lipm_com_from_zmp(np.array([f.zmp_xy for f in plan]), 1.0 / FPS, self.com_height_m)
            for f, c in zip(plan, com_xy, strict=True):
                self._set_targets(tasks, hand_rot, f.targets, f.swing, f.lift, c)
                frames.append(self._solve(cfg, tasks, limits, com_goal_xy=c))
        else:
            for f in plan:
                self._set_targets(tasks, hand_rot, f.targets, f.swing, f.lift, f.pelvis_xy)
                frames.append(self._solve(cfg, tasks, limits))
        q = np.array(frames)
        q[:, 7:] = np.clip(q[:, 7:], self.joint_range[:, 0], self.joint_range[:, 1])
        q[:, 3:7] = math_np.normalize(q[:, 3:7])
        clip = self.kin.clip_from_root_and_joints(FPS, q[:, :3], q[:, 3:7], q[:, 7:],
                                                  name=name or f"procedural_{seed:04d}")
        clip.extras["generator_version"] = np.array(GENERATOR_VERSION)
        clip.extras["balanced"] = np.array(self.balanced)
        clip.extras["stoop_weight"] = np.array(self.stoop_weight)
        clip.extras["tasks"] = np.array(self.tasks)
        return clip


def generator_version(clip: MotionClip) -> int:
    """The generator version a procedural clip was made with (1: before versions were stored)."""
    return int(clip.extras.get("generator_version", 1))


def is_balanced(clip: MotionClip) -> bool:
    """Whether a procedural clip was made with ``balanced=True`` (clips before the flag: no)."""
    return bool(clip.extras.get("balanced", False))


def is_tasks(clip: MotionClip) -> bool:
    """Whether a clip was made of task segments (``TASK_SEGMENT_WEIGHTS``; False for older clips)."""
    return bool(clip.extras.get("tasks", False))


def stoop_weight(clip: MotionClip) -> float:
    """The ``stoop`` segments' probability a procedural clip was made with (clips before it: 0)."""
    return float(clip.extras.get("stoop_weight", 0.0))


def _blend(a: _Targets, b: _Targets, s: float) -> _Targets:
    return _Targets(
        pelvis_xy=(1 - s) * a.pelvis_xy + s * b.pelvis_xy,
        pelvis_z=(1 - s) * a.pelvis_z + s * b.pelvis_z,
        pelvis_yaw=(1 - s) * a.pelvis_yaw + s * b.pelvis_yaw,
        pelvis_pitch=(1 - s) * a.pelvis_pitch + s * b.pelvis_pitch,
        hands_h=(1 - s) * a.hands_h + s * b.hands_h,
        feet={k: ((1 - s) * a.feet[k][0] + s * b.feet[k][0], (1 - s) * a.feet[k][1] + s * b.feet[k][1])
              for k in a.feet},
    )
