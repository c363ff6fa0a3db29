"""ceer-motions play renders a clip offscreen to MP4 (OSMesa; make test installs libosmesa6)."""

import ctypes.util
import os
import subprocess
import sys

import numpy as np
import pytest

from ceer_envs.motion import G1Kinematics, save_motion
from ceer_envs.motion.play import frames_to_show


def test_frames_to_show():
    kin = G1Kinematics.shared()
    q = np.tile(kin.model.key("stand").qpos, (51, 1))
    clip = kin.clip_from_root_and_joints(50.0, q[:, :3], q[:, 3:7], q[:, 7:])
    assert frames_to_show(clip, 25.0).tolist() == list(range(0, 51, 2))


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is None, reason="needs libosmesa6 (installed by make test)")
def test_play_to_mp4(tmp_path):
    kin = G1Kinematics.shared()
    q = np.tile(kin.model.key("stand").qpos, (6, 1))
    path = save_motion(kin.clip_from_root_and_joints(50.0, q[:, :3], q[:, 3:7], q[:, 7:], name="s"), tmp_path / "s.npz")
    out = tmp_path / "s.mp4"
    env = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"}
    proc = subprocess.run([sys.executable, "-m", "ceer_envs.motion.cli", "play", str(path), "--mp4", str(out),
                           "--fps", "25", "--width", "64", "--height", "48"], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    import imageio.v2 as imageio

    reader = imageio.get_reader(out, format="FFMPEG")
    frame = reader.get_data(0)
    assert reader.count_frames() == 3 and frame.shape == (48, 64, 3)  # 0.12 s at 25 fps
    assert frame.std() > 1.0  # not a blank image
    reader.close()


def test_play_without_gl_backend_is_a_clear_error(tmp_path):
    kin = G1Kinematics.shared()
    q = np.tile(kin.model.key("stand").qpos, (3, 1))
    path = save_motion(kin.clip_from_root_and_joints(50.0, q[:, :3], q[:, 3:7], q[:, 7:], name="s"), tmp_path / "s.npz")
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    proc = subprocess.run([sys.executable, "-m", "ceer_envs.motion.cli", "play", str(path), "--mp4",
                           str(tmp_path / "x.mp4")], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 1 and "MUJOCO_GL" in proc.stderr and "Traceback" not in proc.stderr
