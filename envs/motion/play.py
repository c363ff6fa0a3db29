"""Play a clip: in the MuJoCo viewer, or rendered offscreen to an MP4 (kinematic playback).

Offscreen rendering needs an OpenGL backend chosen before MuJoCo is imported:
``MUJOCO_GL=egl`` on a GPU machine, ``MUJOCO_GL=osmesa`` (Debian: libosmesa6) on a CPU
one; writing MP4 needs the ``render`` extra (imageio, imageio-ffmpeg).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import mujoco
import numpy as np

from ceer_envs.atomic import replacing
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
    if not os.environ.get("MUJOCO_GL"):
        raise RuntimeError("offscreen rendering needs MUJOCO_GL set before start: MUJOCO_GL=osmesa "
                           "(apt-get install libosmesa6) or MUJOCO_GL=egl")
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise RuntimeError("writing MP4 needs the render extra: pip install 'ceer[render]'") from None
    model = compile_g1(G1Options(visual=True))
    model.vis.global_.offwidth = max(width, model.vis.global_.offwidth)
    model.vis.global_.offheight = max(height, model.vis.global_.offheight)
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.distance, cam.elevation, cam.azimuth = 3.0, -15.0, 135.0
    out = Path(out)
    renderer = mujoco.Renderer(model, height, width)
    try:
        with replacing(out) as tmp, imageio.get_writer(tmp, fps=fps, codec="libx264", macro_block_size=8) as writer:
            for f in frames_to_show(clip, fps):
                data.qpos[:] = _qpos(clip, f)
                mujoco.mj_forward(model, data)
                cam.lookat[:] = data.qpos[0:3]
                renderer.update_scene(data, camera=cam)
                writer.append_data(renderer.render())
    finally:
        renderer.close()
    return out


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
