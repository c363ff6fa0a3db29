"""Videos and plots of evaluated episodes (``ceer-eval tracking --video DIR --plots DIR``).

Per recorded episode ``i`` of clip ``C``:

* ``DIR/<i>_<C>.npz``: its trajectory (``ceer_envs.render``): the robot's qpos per frame, the
  commanded hand targets (blue spheres), the hands' impedance targets x_ref + F/Kp (green) and the
  spring forces at the push points (red arrows, 2 cm per N);
* ``DIR/<i>_<C>.mp4``: that trajectory rendered offscreen, 25 fps;
* ``PLOTS/<i>_<C>.png``: the hands' position error over time, the commanded against the achieved
  paths of the hands and of the root (top view), the root's displacement over the command's 1 s
  horizon against the command's (x, y and yaw), and the spring forces, with the kicks marked;
  below, the posture: the pelvis's height against the reference's, and the hips', knees' and
  waist's pitch against the reference's (``POSTURE_JOINTS``), where a crouch shows.
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ceer_envs import math_np
from ceer_envs.atomic import replacing
from ceer_envs.command import horizon_frames, root_motion_h
from ceer_envs.mdp.forces import POINT_NAMES
from ceer_envs.render import ARROW_M_PER_N, render_mp4_subprocess, save_trajectory
from ceer_rl.metrics import EpisodeTrace
from ceer_robots.g1 import JOINT_NAMES

POSTURE_JOINTS = ("left_hip_pitch_joint", "right_hip_pitch_joint", "left_knee_joint", "right_knee_joint",
                  "waist_pitch_joint")
"""The joints of the plots' posture panel (achieved minus reference)."""


@dataclass
class EpisodeMedia:
    """What a video or plot of one episode needs beyond its :class:`EpisodeTrace` (per frame)."""

    qpos: list = field(default_factory=list)            # (nq,)
    hand_command_w: list = field(default_factory=list)  # (2, 3) the command's hand targets, world frame
    hand_target_w: list = field(default_factory=list)   # (2, 3) the targets the hands are judged against
    point_pos_w: list = field(default_factory=list)     # (3, 3) the push points
    force_w: list = field(default_factory=list)         # (3, 3) the spring forces at them (N)

    def append(self, qpos, hand_command_w, hand_target_w, point_pos_w, force_w) -> None:
        for name, v in zip(("qpos", "hand_command_w", "hand_target_w", "point_pos_w", "force_w"),
                           (qpos, hand_command_w, hand_target_w, point_pos_w, force_w), strict=True):
            getattr(self, name).append(np.array(v, dtype=float))


def media_name(index: int, clip: str) -> str:
    """File stem of episode ``index`` of ``clip`` (characters other than letters, digits, ``-_.`` as ``_``)."""
    return f"{index:03d}_{re.sub(r'[^A-Za-z0-9_.-]', '_', clip)}"


def write_video(trace: EpisodeTrace, media: EpisodeMedia, out_dir: Path, index: int) -> Path:
    """The episode's trajectory file and its MP4 in ``out_dir``; returns the MP4's path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = media_name(index, trace.clip)
    forces = np.asarray(media.force_w)
    traj = save_trajectory(out_dir / f"{stem}.npz", trace.dt, np.asarray(media.qpos),
                           spheres={"command": np.asarray(media.hand_command_w),
                                    "impedance": np.asarray(media.hand_target_w)},
                           arrows={"force": np.concatenate((np.asarray(media.point_pos_w), forces * ARROW_M_PER_N),
                                                           axis=-1)})
    return render_mp4_subprocess(traj, out_dir / f"{stem}.mp4")


def root_displacements(trace: EpisodeTrace) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (s) of the frames with a full horizon before them, the root's achieved motion over the
    horizon up to each (heading frame of its start: dx, dy, dyaw) and the command's for it. Shapes
    (F,), (F, 3), (F, 3)"""
    h = horizon_frames(1.0 / trace.dt)
    n = len(trace.root_command)
    if n <= h:
        return np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3))
    pos, quat = np.asarray(trace.root_pos_w), np.asarray(trace.root_quat_w)
    achieved = root_motion_h(pos[:-h], quat[:-h], pos[h:], quat[h:])
    return (np.arange(h, n) + 1) * trace.dt, achieved, np.asarray(trace.root_command)[:-h]


def commanded_root_path(trace: EpisodeTrace) -> np.ndarray:
    """Where each command asked the pelvis to be one horizon later (world x, y): the pelvis then
    plus the command's root motion turned by its heading. Shape: (F, 2), aligned with
    :func:`root_displacements`."""
    h = horizon_frames(1.0 / trace.dt)
    if len(trace.root_command) <= h:
        return np.zeros((0, 2))
    pos, quat = np.asarray(trace.root_pos_w)[:-h], np.asarray(trace.root_quat_w)[:-h]
    step = np.zeros((len(pos), 3))
    step[:, 0:2] = np.asarray(trace.root_command)[:-h, 0:2]
    heading = math_np.quat_from_yaw(math_np.yaw_from_quat(quat))
    return (pos + math_np.quat_rotate(heading, step))[:, 0:2]


def joint_errors_rad(trace: EpisodeTrace, joints: tuple[str, ...] = POSTURE_JOINTS) -> np.ndarray:
    """Per frame, achieved minus reference position of ``joints`` (rad). Shape: (F, len(joints))"""
    cols = [JOINT_NAMES.index(j) for j in joints]
    return np.asarray(trace.joint_err_rad, dtype=float).reshape(-1, len(JOINT_NAMES))[:, cols]


def write_plot(trace: EpisodeTrace, media: EpisodeMedia, out_dir: Path, index: int) -> Path:
    """The episode's PNG (see the module docstring) in ``out_dir``, written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    t = (np.arange(len(trace.ee_pos_err_m)) + 1) * trace.dt
    err = np.asarray(trace.ee_pos_err_m)
    hands, targets = np.asarray(trace.ee_pos_w), np.asarray(media.hand_target_w)
    pelvis = np.asarray(trace.root_pos_w)
    t_root, achieved, commanded = root_displacements(trace)
    fig, ax = plt.subplots(3, 3, figsize=(15, 12.5))
    ax[0, 0].plot(t, err[:, 0], label="left hand")
    ax[0, 0].plot(t, err[:, 1], label="right hand")
    ax[0, 0].set(title="EE position error", xlabel="t (s)", ylabel="m")
    for k, side in enumerate(("left", "right")):
        line, = ax[0, 1].plot(hands[:, k, 0], hands[:, k, 1], label=f"{side} hand")
        ax[0, 1].plot(targets[:, k, 0], targets[:, k, 1], "--", color=line.get_color(), label=f"{side} target")
    ax[0, 1].set(title="hands, top view (solid: achieved)", xlabel="x (m)", ylabel="y (m)", aspect="equal",
                 adjustable="datalim")
    ax[0, 2].plot(pelvis[:, 0], pelvis[:, 1], label="pelvis")
    if len(t_root):
        path = commanded_root_path(trace)
        ax[0, 2].plot(path[:, 0], path[:, 1], "--", label="commanded (1 s ahead)")
    ax[0, 2].set(title="root, top view", xlabel="x (m)", ylabel="y (m)", aspect="equal", adjustable="datalim")
    for k, name in enumerate(("dx", "dy")):
        line, = ax[1, 0].plot(t_root, achieved[:, k], label=f"{name} achieved")
        ax[1, 0].plot(t_root, commanded[:, k], "--", color=line.get_color(), label=f"{name} commanded")
    ax[1, 0].set(title="root motion over the last 1 s (heading frame)", xlabel="t (s)", ylabel="m")
    ax[1, 1].plot(t_root, achieved[:, 2], label="achieved")
    ax[1, 1].plot(t_root, commanded[:, 2], "--", label="commanded")
    ax[1, 1].set(title="yaw change over the last 1 s", xlabel="t (s)", ylabel="rad")
    force = np.asarray(trace.force_xy_n).reshape(-1, len(POINT_NAMES))
    for k, name in enumerate(POINT_NAMES):
        ax[1, 2].plot(t, force[:, k], label=name)
    for f in trace.kick_frames:
        ax[1, 2].axvline((f + 1) * trace.dt, color="k", lw=0.8, ls=":")
    ax[1, 2].set(title="spring forces, horizontal (dotted: kicks)", xlabel="t (s)", ylabel="N")
    ax[2, 0].plot(t, trace.pelvis_height_off_m, label="pelvis - reference")
    ax[2, 0].set(title="pelvis height against the reference's", xlabel="t (s)", ylabel="m")
    posture = joint_errors_rad(trace)
    for k, name in enumerate(POSTURE_JOINTS):
        ax[2, 1].plot(t, posture[:, k], label=name.removesuffix("_joint"))
    ax[2, 1].set(title="posture: joint minus reference", xlabel="t (s)", ylabel="rad")
    ax[2, 2].axis("off")
    for a in ax.ravel():
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=8)
    fig.suptitle(f"{trace.clip}: episode {index}, {trace.end}")
    fig.tight_layout()
    out = out_dir / f"{media_name(index, trace.clip)}.png"
    with replacing(out) as tmp:
        fig.savefig(tmp, format="png", dpi=80)
    plt.close(fig)
    return out


@dataclass(frozen=True)
class MediaRequest:
    """Videos of the first ``video_episodes`` episodes into ``video_dir`` and a plot of every
    episode into ``plots_dir`` (``ceer_rl.media``); None: not made."""

    video_dir: Path | None = None
    plots_dir: Path | None = None
    video_episodes: int | None = None
    """None: every episode."""


def write_media(traces: list[EpisodeTrace], recorded: list[EpisodeMedia], media: MediaRequest) -> dict:
    """The videos and plots ``media`` asks for (``ceer_rl.media``); returns their paths."""
    made = {"videos": [], "plots": []}
    for i, (trace, rec) in enumerate(zip(traces, recorded, strict=True)):
        if not trace.ee_pos_err_m:
            continue
        if media.plots_dir is not None:
            made["plots"].append(str(write_plot(trace, rec, media.plots_dir, i)))
        if media.video_dir is not None and (media.video_episodes is None or i < media.video_episodes):
            made["videos"].append(str(write_video(trace, rec, media.video_dir, i)))
            print(f"wrote {made['videos'][-1]}", file=sys.stderr, flush=True)
    return made
