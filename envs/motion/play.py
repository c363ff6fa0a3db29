"""Play a clip: in the MuJoCo viewer, or rendered offscreen to an MP4 (kinematic playback).

Offscreen rendering (``ceer_envs.render``) needs an OpenGL backend chosen before MuJoCo is
imported: ``MUJOCO_GL=egl`` on a GPU machine, ``MUJOCO_GL=osmesa`` (Debian: libosmesa6) on a CPU
one; writing MP4 needs the ``render`` extra (imageio, imageio-ffmpeg).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ceer_envs.motion.clip import MotionClip
from ceer_robots.g1 import G1Options, compile_g1


def _qpos(clip: MotionClip, frame: int) -> np.ndarray:
    return np.concatenate((clip.root_pos_w[frame], clip.root_quat_w[frame], clip.joint_pos[frame]))


def frames_to_show(clip: MotionClip, fps: float) -> np.ndarray:
    """Clip frame indices at ``fps`` (nearest frame)."""
    n = int(np.floor(clip.duration_s * fps + 1e-9)) + 1
    return np.minimum(np.round(np.arange(n) / fps * clip.fps).astype(int), clip.num_frames - 1)


def render_mp4(clip: MotionClip, out: Path, fps: float = 25.0, width: int = 480, height: int = 360) -> Path:
    """Render ``clip`` with a camera that follows the pelvis; write ``out`` atomically."""
    from ceer_envs.render import write_mp4

    return write_mp4(np.stack([_qpos(clip, f) for f in frames_to_show(clip, fps)]), Path(out), fps, width, height,
                     where=clip.name)


def view(clip: MotionClip, loop: bool = True) -> None:
    """Play in the interactive viewer at real time (needs a display)."""
    import mujoco.viewer

    model = compile_g1(G1Options(visual=True))
    data = mujoco.MjData(model)
    with mujoco.viewer.launch_passive(model, data) as viewer:
        while viewer.is_running():
            for f in range(clip.num_frames):
                if not viewer.is_running():
                    return
                data.qpos[:] = _qpos(clip, f)
                mujoco.mj_forward(model, data)
                viewer.sync()
                time.sleep(1.0 / clip.fps)
            if not loop:
                return
