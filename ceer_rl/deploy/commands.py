"""Where a deployed student's EE-root commands come from, and what its motion is judged against.

* :class:`ClipCommands`: a motion clip played as commands, as a skill or a waypoint tracker would
  send them: the clip's hands in its pelvis's heading frame and its pelvis height, and the root
  target (the clip's pelvis placed where the episode started, on the leash of
  ``ceer_envs.mdp.motion_reference``) one horizon ahead, relative to the robot's pelvis, which the
  robot's localisation gives (here: the simulator's state). The same definitions as the envs'
  ``command_ee``, from the same functions.
* :class:`FileCommands`: a command CSV (``ceer_envs.command``), row by row at the policy rate,
  from a standing start; :class:`TeleopCommands`: a teleoperation device's commands, live.

Each gives, per policy step, a :class:`Reference`: the command and the targets the evaluation
measures against (``ceer-eval tracking``'s definitions).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ceer_envs import math_np
from ceer_envs.command import (
    ee_root_command,
    hand_targets_w,
    read_command_csv,
    resample_commands,
    root_motion_h,
    standing_start_height_m,
)
from ceer_envs.mdp.forces import POINT_SITES, site_reference_w
from ceer_envs.mdp.motion_reference import anchored_targets, leashed_placement, place_planar
from ceer_envs.motion.library import MotionLibrary
from ceer_envs.tasks.track_cfg import MotionCfg
from ceer_envs.tasks.track_eval import HAND_BODIES


@dataclass(frozen=True)
class Reference:
    """One policy step's command and targets (world frame)."""

    command: np.ndarray
    """The 16-D EE-root command sent to the policy. Shape: (16,)"""
    point_ref_w: np.ndarray
    """Reference positions of the push points (left hand, right hand, torso): the springs' x_ref. Shape: (3, 3)"""
    point_ref_vel_w: np.ndarray
    hand_quat_w: np.ndarray
    """The orientations the hands are judged against. Shape: (2, 4)"""
    pelvis_height_m: float
    """The reference pelvis height a fall is judged against."""
    pelvis_quat_w: np.ndarray
    """The reference pelvis orientation the tilt of a fall is judged against. Shape: (4,)"""
    joint_pos_rad: np.ndarray
    """The reference joint positions (the clip's; a command file's standing pose). Shape: (29,)"""


class ClipCommands:
    """A clip's commands for a robot that starts on the clip's first frame (see the module docstring)."""

    def __init__(self, path: Path, model, horizon_s: float, leash_m: float | None = None,
                 leash_rad: float | None = None) -> None:
        self.library = MotionLibrary.from_paths([Path(path)])
        if self.library.num_clips != 1:
            raise ValueError(f"{path}: expected one clip, found {self.library.num_clips}")
        self.name = self.library.names[0]
        bodies = tuple(model.body(i).name for i in range(1, model.nbody))
        if self.library.body_names != bodies:
            raise ValueError(f"{path}: the clip's bodies {self.library.body_names[:3]}... are not the G1's")
        defaults = MotionCfg()
        self.leash_m = defaults.root_leash_m if leash_m is None else leash_m
        self.leash_rad = defaults.root_leash_rad if leash_rad is None else leash_rad
        self.horizon_s = horizon_s
        sites = [model.site(s).id for s in POINT_SITES]
        self.point_body = model.site_bodyid[sites] - 1  # the clip's body arrays exclude the world body
        self.site_local = model.site_pos[sites].copy()
        self.hand_body = np.array([model.body(b).id - 1 for b in HAND_BODIES])
        self.duration_s = float(self.library.durations_s[0])
        self.placement = np.zeros((1, 3))

    def start_state(self) -> tuple[np.ndarray, np.ndarray]:
        """qpos and qvel of the clip's first frame (the robot starts on it); resets the placement."""
        self.placement[:] = 0.0
        fr = self.library.frame(np.zeros(1, int), np.zeros(1))
        qpos = np.concatenate((fr.body_pos_w[0, 0], fr.body_quat_w[0, 0], fr.joint_pos[0]))
        ang_b = math_np.quat_rotate_inverse(fr.body_quat_w[:, 0], fr.body_ang_vel_w[:, 0])[0]
        return qpos, np.concatenate((fr.body_lin_vel_w[0, 0], ang_b, fr.joint_vel[0]))

    def ended(self, t_s: float) -> bool:
        return t_s >= self.duration_s

    def reference(self, t_s: float, pelvis_pos_w: np.ndarray, pelvis_quat_w: np.ndarray) -> Reference:
        """The command at time ``t_s`` of the clip for a robot whose pelvis is at the given pose."""
        clip, t = np.zeros(1, int), np.array([t_s])
        fr = self.library.frame(clip, t)
        pos, quat, lin, ang = anchored_targets(pelvis_pos_w[None, 0:2], math_np.yaw_from_quat(pelvis_quat_w[None]), fr)
        ref_yaw = math_np.yaw_from_quat(fr.body_quat_w[:, 0])
        self.placement = leashed_placement(self.placement, fr.body_pos_w[:, 0], ref_yaw, pelvis_pos_w[None, 0:2],
                                           math_np.yaw_from_quat(pelvis_quat_w[None]), self.leash_m, self.leash_rad)
        future_pos, future_quat = self.library.root_at(clip, t + self.horizon_s)
        future_pos, future_yaw = place_planar(self.placement, future_pos, math_np.yaw_from_quat(future_quat))
        motion = root_motion_h(pelvis_pos_w[None], pelvis_quat_w[None], future_pos, math_np.quat_from_yaw(future_yaw))
        b = self.point_body
        x_ref, v_ref = site_reference_w(pos[:, b], quat[:, b], lin[:, b], ang[:, b], self.site_local)
        hand_quat = quat[:, self.hand_body]
        command = ee_root_command(pos[:, 0], quat[:, 0], motion, x_ref[:, :2], hand_quat)
        return Reference(command=command[0], point_ref_w=x_ref[0], point_ref_vel_w=v_ref[0], hand_quat_w=hand_quat[0],
                         pelvis_height_m=float(pos[0, 0, 2]), pelvis_quat_w=quat[0, 0], joint_pos_rad=fr.joint_pos[0])


class CommandStream:
    """Commands for a robot that starts standing at the origin, judged against their own hand
    targets (placed at the robot's pelvis: ``ceer_envs.command.hand_targets_w``) and, for a fall,
    against the pelvis heights ``pelvis_height_m`` (one per policy step; the last holds after)."""

    def __init__(self, name: str, policy_hz: int, stand_qpos: np.ndarray, pelvis_height_m: np.ndarray) -> None:
        self.name, self.policy_hz, self.stand_qpos = name, policy_hz, stand_qpos
        self.pelvis_height_m = np.asarray(pelvis_height_m, dtype=float)

    def start_state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.stand_qpos.copy(), np.zeros(len(self.stand_qpos) - 1)

    def ended(self, t_s: float) -> bool:
        return False

    def command_at(self, k: int) -> np.ndarray:
        """The command (16,) of policy step ``k``."""
        raise NotImplementedError

    def reference(self, t_s: float, pelvis_pos_w: np.ndarray, pelvis_quat_w: np.ndarray) -> Reference:
        """The command of time ``t_s``; the torso has no reference (the springs do not push it)."""
        k = int(round(t_s * self.policy_hz))
        command = self.command_at(k)
        hand_pos, hand_quat = hand_targets_w(command[None], pelvis_pos_w[None],
                                             math_np.yaw_from_quat(pelvis_quat_w[None]))
        stand_tilt = math_np.quat_mul(math_np.quat_from_yaw(math_np.yaw_from_quat(pelvis_quat_w[None])),
                                      self.stand_qpos[None, 3:7])[0]
        return Reference(command=command, point_ref_w=np.vstack((hand_pos[0], np.zeros(3))),
                         point_ref_vel_w=np.zeros((3, 3)), hand_quat_w=hand_quat[0],
                         pelvis_height_m=float(self.pelvis_height_m[min(k, len(self.pelvis_height_m) - 1)]),
                         pelvis_quat_w=stand_tilt, joint_pos_rad=self.stand_qpos[7:].copy())


class FileCommands(CommandStream):
    """A command file's rows at the policy rate, from a standing start; it ends with its last row."""

    def __init__(self, path: Path, policy_hz: int, stand_qpos: np.ndarray) -> None:
        t, commands = read_command_csv(path)
        self.rows = resample_commands(t, commands, policy_hz)
        if len(self.rows) < 2:
            raise ValueError(f"--commands {path}: fewer than 2 rows 1/{policy_hz} s apart")
        super().__init__(Path(path).stem, policy_hz, stand_qpos,
                         standing_start_height_m(self.rows[:, 2], float(stand_qpos[2]), policy_hz))
        self.duration_s = (len(self.rows) - 1) / policy_hz

    def ended(self, t_s: float) -> bool:
        return t_s >= self.duration_s

    def command_at(self, k: int) -> np.ndarray:
        return self.rows[min(k, len(self.rows) - 1)]


class TeleopCommands(CommandStream):
    """The commands of a teleoperation device (``ceer_rl.teleop.KeyboardTeleop``: ``command()``),
    read at every policy step, from a standing start; it never ends. A fall is judged against the
    commanded pelvis height."""

    def __init__(self, device, policy_hz: int, stand_qpos: np.ndarray, name: str = "keyboard",
                 poll=None) -> None:
        """``poll()``: called before each reading (e.g. to hand the device the keys pressed)."""
        super().__init__(name, policy_hz, stand_qpos, np.array([float(stand_qpos[2])]))
        self.device, self.poll = device, poll

    def command_at(self, k: int) -> np.ndarray:
        if self.poll is not None:
            self.poll()
        command = np.asarray(self.device.command(), dtype=float)
        self.pelvis_height_m = command[2:3]
        return command
