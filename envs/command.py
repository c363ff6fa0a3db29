"""The EE-root command: the 16-D interface between every planner/skill and the low-level policy.

Order of the 16 numbers (``COLUMNS``):

    root_x, root_y, root_z, root_yaw,
    left_x, left_y, left_z, left_rx, left_ry, left_rz,
    right_x, right_y, right_z, right_rx, right_ry, right_rz

* ``root_x, root_y`` (m) and ``root_yaw`` (rad, wrapped to [-pi, pi)): the root target's
  motion over the next ``ROOT_HORIZON_S`` (1 s), in the robot's current heading frame
  (yaw-only rotation of the pelvis): where the pelvis should be, and how much it should have
  turned, one horizon from now. It is velocity-like (m and rad per second, averaged over the
  horizon): what a joystick, a VR rig or a waypoint tracker gives; a heading-frame velocity
  (vx, vy) and turning rate held over the horizon give the arc :func:`root_motion_from_velocity`
  (the keyboard's and the walker's commands), and :func:`velocity_from_root_motion` reads the
  velocity back. ``root_z`` (m): the absolute pelvis height of the target now.
* each hand: position (m) and orientation as a rotation vector (rad) in the heading frame of
  the root target now (origin at the target pelvis, yaw-only rotation).

From a clip (:func:`commands_from_clip`) the root part of frame k is the clip's pelvis motion
from frame k to frame k + 50 (clamped at the clip's last frame, where the reference stands
still), seen in frame k's heading. The envs (``CEER/G1Track-v0``, ``CEER/G1EERoot-v0``:
``command_ee``) use the same definition with the robot in the reference's place: where the root
target (the clip's pelvis placed where the episode started, ``ceer_envs.mdp.motion_reference``)
will be one horizon from now, relative to the robot's pelvis and heading now. While the robot
keeps up with the clip this is the clip's own motion; a lag adds to it, as a waypoint tracker's
command grows when the robot falls behind. 50 Hz. A command file is a CSV with the header ``t``
+ ``COLUMNS``.
"""

from __future__ import annotations

import csv
import os
from dataclasses import astuple, dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np
from ceer_envs.atomic import replacing
from ceer_robots.g1 import EE_SITES

if TYPE_CHECKING:
    from ceer_envs.motion import G1Kinematics, MotionClip

COLUMNS: tuple[str, ...] = (
    "root_x", "root_y", "root_z", "root_yaw",
    "left_x", "left_y", "left_z", "left_rx", "left_ry", "left_rz",
    "right_x", "right_y", "right_z", "right_rx", "right_ry", "right_rz",
)
COMMAND_DIM = len(COLUMNS)
ROOT_HORIZON_S = 1.0
"""The horizon of the command's root part (s): the root target's motion over the next second."""


@dataclass(frozen=True)
class EERootCommand:
    """One EE-root command; see the module docstring for frames and units."""

    root_x: float
    root_y: float
    root_z: float
    root_yaw: float
    left_x: float
    left_y: float
    left_z: float
    left_rx: float
    left_ry: float
    left_rz: float
    right_x: float
    right_y: float
    right_z: float
    right_rx: float
    right_ry: float
    right_rz: float

    def to_array(self) -> np.ndarray:
        return np.array(astuple(self), dtype=np.float64)

    @classmethod
    def from_array(cls, values: np.ndarray) -> EERootCommand:
        values = np.asarray(values, dtype=np.float64).reshape(-1)
        if values.shape != (COMMAND_DIM,):
            raise ValueError(f"EERootCommand.from_array: expected {COMMAND_DIM} values, got {values.shape[0]}")
        if not np.isfinite(values).all():
            raise ValueError(f"EERootCommand.from_array: non-finite value in {values.tolist()}")
        return cls(*map(float, values))


assert tuple(f.name for f in fields(EERootCommand)) == COLUMNS


def heading_quat(quat_w: np.ndarray) -> np.ndarray:
    """Yaw-only part of orientations. Shape: (..., 4)."""
    return math_np.quat_from_yaw(math_np.yaw_from_quat(quat_w))


def root_motion_h(root_pos_w: np.ndarray, root_quat_w: np.ndarray, future_pos_w: np.ndarray,
                  future_quat_w: np.ndarray) -> np.ndarray:
    """The root's motion from a pose to a later one, in the first pose's heading frame:
    (dx, dy, dyaw) in m, m and rad (yaw wrapped to [-pi, pi)). Shapes (N, 3), (N, 4) x 2 -> (N, 3)"""
    out = np.empty((root_pos_w.shape[0], 3))
    out[:, 0:2] = math_np.quat_rotate_inverse(heading_quat(root_quat_w), future_pos_w - root_pos_w)[:, 0:2]
    out[:, 2] = math_np.wrap_angle(math_np.yaw_from_quat(future_quat_w) - math_np.yaw_from_quat(root_quat_w))
    return out


def root_motion_from_velocity(lin_vel_h: np.ndarray, yaw_rate: np.ndarray,
                              horizon_s: float = ROOT_HORIZON_S) -> np.ndarray:
    """The root motion over ``horizon_s`` of a pelvis that holds a heading-frame velocity
    (vx, vy in m/s, ``lin_vel_h`` (N, 2)) and a turning rate (rad/s, ``yaw_rate`` (N,)): the exact
    arc, in the heading frame it starts in. What a joystick's (vx, vy, wz) becomes as a command's
    root part: x = (sin(wT) vx - (1 - cos wT) vy) / w, y = ((1 - cos wT) vx + sin(wT) vy) / w,
    yaw = wT (the straight line vT at w = 0). Returns (N, 3): (dx, dy, dyaw), yaw wrapped."""
    v, w = np.asarray(lin_vel_h, dtype=np.float64), np.asarray(yaw_rate, dtype=np.float64)
    a, b = _arc_coefficients(w, horizon_s)
    out = np.empty((v.shape[0], 3))
    out[:, 0] = a * v[:, 0] - b * v[:, 1]
    out[:, 1] = b * v[:, 0] + a * v[:, 1]
    out[:, 2] = math_np.wrap_angle(w * horizon_s)
    return out


def velocity_from_root_motion(root_motion: np.ndarray, horizon_s: float = ROOT_HORIZON_S
                              ) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of :func:`root_motion_from_velocity`: the constant heading-frame velocity (N, 2)
    and turning rate (N,) whose arc over ``horizon_s`` is ``root_motion`` (N, 3); turns of more
    than half a circle per horizon are read wrapped."""
    m = np.asarray(root_motion, dtype=np.float64)
    w = m[:, 2] / horizon_s
    a, b = _arc_coefficients(w, horizon_s)
    det = a * a + b * b
    v = np.stack(((a * m[:, 0] + b * m[:, 1]) / det, (a * m[:, 1] - b * m[:, 0]) / det), axis=1)
    return v, w


def _arc_coefficients(w: np.ndarray, horizon_s: float) -> tuple[np.ndarray, np.ndarray]:
    """sin(wT) / w and (1 - cos wT) / w, with their limits T and w T^2 / 2 near w = 0."""
    wt = w * horizon_s
    small = np.abs(wt) < 1e-6
    safe = np.where(small, 1.0, w)
    a = np.where(small, horizon_s * (1.0 - wt**2 / 6.0), np.sin(wt) / safe)
    b = np.where(small, w * horizon_s**2 / 2.0, (1.0 - np.cos(wt)) / safe)
    return a, b


def ee_root_command(
    root_pos_w: np.ndarray,
    root_quat_w: np.ndarray,
    root_motion: np.ndarray,
    hand_pos_w: np.ndarray,
    hand_quat_w: np.ndarray,
) -> np.ndarray:
    """Batched commands from the root target now (pos (N, 3), quat (N, 4)), its motion over the
    horizon (:func:`root_motion_h`, (N, 3)) and the hands ((N, 2, 3), (N, 2, 4), left first).

    Returns: (N, 16) in ``COLUMNS`` order.
    """
    n = root_pos_w.shape[0]
    out = np.empty((n, COMMAND_DIM))
    out[:, 0:2] = root_motion[:, 0:2]
    out[:, 2] = root_pos_w[:, 2]
    out[:, 3] = root_motion[:, 2]
    tgt_h = heading_quat(root_quat_w)
    for k in range(2):
        rel = math_np.quat_rotate_inverse(tgt_h, hand_pos_w[:, k] - root_pos_w)
        rot = math_np.quat_to_rotvec(math_np.quat_mul(math_np.quat_conj(tgt_h), hand_quat_w[:, k]))
        out[:, 4 + 6 * k: 7 + 6 * k] = rel
        out[:, 7 + 6 * k: 10 + 6 * k] = rot
    return out


def horizon_frames(fps: float) -> int:
    """Frames of a clip at ``fps`` in ``ROOT_HORIZON_S``."""
    return int(round(ROOT_HORIZON_S * fps))


def commands_from_clip(clip: MotionClip, kinematics: G1Kinematics | None = None) -> np.ndarray:
    """The (T, 16) commands of a clip (see the module docstring)."""
    from ceer_envs.motion import G1Kinematics

    kin = kinematics or G1Kinematics.shared()
    clip = clip.in_joint_order()
    sites = (EE_SITES["left"], EE_SITES["right"])
    fk = kin.forward(clip.root_pos_w, clip.root_quat_w, clip.joint_pos, sites=sites)
    hand_pos = np.stack([fk["site_pos_w"][s] for s in sites], axis=1)
    hand_quat = np.stack([fk["site_quat_w"][s] for s in sites], axis=1)
    future = np.minimum(np.arange(clip.num_frames) + horizon_frames(clip.fps), clip.num_frames - 1)
    motion = root_motion_h(clip.root_pos_w, clip.root_quat_w, clip.root_pos_w[future], clip.root_quat_w[future])
    return ee_root_command(clip.root_pos_w, clip.root_quat_w, motion, hand_pos, hand_quat)


def resample_commands(t: np.ndarray, commands: np.ndarray, fps: float = 50.0) -> np.ndarray:
    """Commands at times ``t`` (s, increasing) as (K, 16) rows at ``fps`` from ``t[0]`` to ``t[-1]``,
    each column interpolated linearly (a command file may have any rate)."""
    if len(t) == 0:
        raise ValueError("resample_commands: no commands")
    k = int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    times = t[0] + np.arange(k) / fps
    return np.stack([np.interp(times, t, commands[:, c]) for c in range(COMMAND_DIM)], axis=1)


COMMAND_START_S = 0.5
"""A command file's episode starts standing; the reference pelvis height eases from the standing
height to the commands' ``root_z`` over this long (s)."""


def standing_start_height_m(root_z_m: np.ndarray, stand_z_m: float, fps: float) -> np.ndarray:
    """The pelvis height a command file's episode is judged against, frame by frame: the rows'
    ``root_z`` (T,), eased from ``stand_z_m`` at the start over ``COMMAND_START_S`` (linearly)."""
    ease = np.maximum(0.0, 1.0 - np.arange(len(root_z_m)) / fps / COMMAND_START_S)
    return root_z_m + (stand_z_m - root_z_m[0]) * ease


def hand_targets_w(command: np.ndarray, pelvis_pos_w: np.ndarray, heading_yaw: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The world poses the commands (N, 16) ask of the hands of robots whose pelvis is at
    ``pelvis_pos_w`` (N, 3) with heading ``heading_yaw`` (N,): positions (N, 2, 3) and orientations
    (N, 2, 4), left first. The hands are given in the heading frame of a pelvis at the robot's x, y
    and the command's height ``root_z`` (as the envs' ``command_ee`` gives them)."""
    n = command.shape[0]
    h = math_np.quat_from_yaw(heading_yaw)
    origin = np.concatenate((pelvis_pos_w[:, 0:2], command[:, 2:3]), axis=1)
    pos, quat = np.empty((n, 2, 3)), np.empty((n, 2, 4))
    for k in range(2):
        pos[:, k] = origin + math_np.quat_rotate(h, command[:, 4 + 6 * k: 7 + 6 * k])
        quat[:, k] = math_np.quat_mul(h, math_np.rotvec_to_quat(command[:, 7 + 6 * k: 10 + 6 * k]))
    return pos, quat


class CommandFileError(ValueError):
    """A command CSV breaks the format (names the file, row/column and expectation)."""


def write_command_csv(path: str | os.PathLike, t_s: np.ndarray, commands: np.ndarray) -> Path:
    """Write a command file atomically: header ``t`` + COLUMNS, one row per command."""
    path = Path(path)
    commands = np.asarray(commands, dtype=float)
    t_s = np.asarray(t_s, dtype=float)
    if commands.ndim != 2 or commands.shape[1] != COMMAND_DIM or t_s.shape != (commands.shape[0],):
        raise ValueError(f"write_command_csv: expected t (T,) and commands (T, {COMMAND_DIM}), "
                         f"got {t_s.shape} and {commands.shape}")
    with replacing(path) as tmp, tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("t", *COLUMNS))
        for ti, row in zip(t_s, commands, strict=True):
            w.writerow([f"{ti:.6f}", *(f"{v:.9g}" for v in row)])
    return path


def read_command_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a command file: (t (T,), commands (T, 16)); columns may come in any order."""
    path = Path(path)
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise CommandFileError(f"{path}: empty file, expected a header 't,{','.join(COLUMNS)}'")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in ("t", *COLUMNS) if c not in header]
    if missing:
        raise CommandFileError(f"{path}: header lacks columns {missing}")
    unknown = [h for h in header if h not in ("t", *COLUMNS)]
    if unknown:
        raise CommandFileError(f"{path}: unknown columns {unknown}")
    idx = [header.index(c) for c in ("t", *COLUMNS)]
    values = np.empty((len(rows) - 1, COMMAND_DIM + 1))
    for r, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise CommandFileError(f"{path}: row {r}: {len(row)} fields, expected {len(header)}")
        for c, i in enumerate(idx):
            try:
                values[r - 2, c] = float(row[i])
            except ValueError:
                raise CommandFileError(f"{path}: row {r}, column '{header[i]}': expected a number, "
                                       f"got {row[i]!r}") from None
            if not np.isfinite(values[r - 2, c]):
                raise CommandFileError(f"{path}: row {r}, column '{header[i]}': expected a finite number")
    back = np.flatnonzero(np.diff(values[:, 0]) <= 0)
    if len(back):
        r = int(back[0]) + 3  # the file's row (the header is row 1) of the first time not after the one before
        raise CommandFileError(f"{path}: row {r}, column 't': {values[r - 2, 0]:g} is not after the previous row's "
                               f"{values[r - 3, 0]:g}; expected strictly increasing times")
    return values[:, 0], values[:, 1:]
