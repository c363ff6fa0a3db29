"""Videos and plots of evaluated episodes (``ceer-eval tracking --video --plots``, ``ceer_rl.media``)."""

import ctypes.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ceer_envs.render import frame_indices, save_trajectory
from ceer_rl.media import commanded_root_path, root_displacements
from ceer_rl.metrics import EpisodeTrace

ROOT = Path(__file__).resolve().parents[1]
HAS_RENDERING = ctypes.util.find_library("OSMesa") is not None and shutil.which("ffprobe") is not None


def test_frames_shown_at_the_video_rate():
    assert frame_indices(51, 0.02, 25.0).tolist() == list(range(0, 51, 2))
    assert frame_indices(10, 0.02, 50.0).tolist() == list(range(10))
    assert frame_indices(1, 0.02, 25.0).tolist() == [0]


def test_a_trajectory_with_a_marker_of_the_wrong_shape_is_refused(tmp_path):
    q = np.zeros((4, 36))
    with pytest.raises(ValueError, match=r"sphere 'command' of shape \(3, 2, 3\); expected .* \(4, K, 3\)"):
        save_trajectory(tmp_path / "t.npz", 0.02, q, spheres={"command": np.zeros((3, 2, 3))})
    with pytest.raises(ValueError, match="arrow 'blue'"):
        save_trajectory(tmp_path / "t.npz", 0.02, q, arrows={"blue": np.zeros((4, 1, 6))})
    assert not (tmp_path / "t.npz").exists()


def test_root_motion_and_commanded_path_of_a_robot_walking_at_1_m_per_s():
    """A pelvis heading +y at 1 m/s for 2 s, commanded 1 m forward (its heading's x) each horizon:
    achieved and commanded motion are both (1, 0, 0), and each command points 1 m ahead on +y."""
    t = EpisodeTrace(clip="c", dt=0.02)
    quat = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])  # yaw +90 deg
    for k in range(100):
        t.root_pos_w.append(np.array([0.0, 0.02 * k, 0.8]))
        t.root_quat_w.append(quat)
        t.root_command.append(np.array([1.0, 0.0, 0.0]))
    times, achieved, commanded = root_displacements(t)
    assert len(times) == 50 and times[0] == pytest.approx(1.02)
    np.testing.assert_allclose(achieved, np.tile([1.0, 0.0, 0.0], (50, 1)), atol=1e-9)
    np.testing.assert_allclose(commanded, np.tile([1.0, 0.0, 0.0], (50, 1)))
    path = commanded_root_path(t)
    np.testing.assert_allclose(path[:, 0], 0.0, atol=1e-9)
    np.testing.assert_allclose(path[:, 1], 0.02 * np.arange(50) + 1.0)


def test_the_posture_panel_reads_the_named_joints_errors():
    """Frames whose joint errors are the joint's index / 100: the hips, knees and waist pitch are
    read from their columns of JOINT_NAMES."""
    from ceer_rl.media import POSTURE_JOINTS, joint_errors_rad
    from ceer_robots.g1 import JOINT_NAMES

    t = EpisodeTrace(clip="c", dt=0.02)
    for _ in range(3):
        t.joint_err_rad.append(np.arange(len(JOINT_NAMES)) / 100.0)
    got = joint_errors_rad(t)
    assert got.shape == (3, len(POSTURE_JOINTS))
    np.testing.assert_allclose(got[0], [0.00, 0.06, 0.03, 0.09, 0.14])  # hip pitch 0, 6; knees 3, 9; waist pitch 14
    assert [JOINT_NAMES[i] for i in (0, 6, 3, 9, 14)] == list(POSTURE_JOINTS)


@pytest.mark.skipif(not HAS_RENDERING, reason="needs libosmesa6 and ffmpeg (installed by .ci/run and make test)")
def test_eval_writes_a_valid_mp4_and_a_plot_per_episode(tmp_path):
    from ceer_envs.motion import G1Kinematics, save_motion

    kin = G1Kinematics.shared()
    q = np.tile(kin.model.key("stand").qpos, (26, 1))  # 0.5 s standing
    clip = save_motion(kin.clip_from_root_and_joints(50.0, q[:, :3], q[:, 3:7], q[:, 7:], name="stand half"),
                       tmp_path / "stand half.npz")
    video, plots = tmp_path / "video", tmp_path / "plots"
    proc = subprocess.run([sys.executable, "-m", "ceer_rl.eval", "tracking",
                           "--policy", str(ROOT / "checkpoints/teacher"), "--motions", str(clip), "--episodes", "2",
                           "--num-envs", "2", "--pushes", "default",
                           "--video", str(video), "--video-episodes", "1", "--plots", str(plots),
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads((tmp_path / "results.json").read_text())
    assert [Path(v).name for v in result["media"]["videos"]] == ["000_stand_half.mp4"]
    assert [Path(p).name for p in result["media"]["plots"]] == ["000_stand_half.png", "001_stand_half.png"]
    duration = subprocess.run(["ffprobe", "-v", "error", "-show_entries", "format=duration", "-of", "csv=p=0",
                               str(video / "000_stand_half.mp4")], capture_output=True, text=True, check=True)
    frames = result["frames"] / 2  # per episode, at 50 Hz
    assert float(duration.stdout) == pytest.approx(frames / 50.0, abs=0.08)
    with np.load(video / "000_stand_half.npz") as z:
        assert z["qpos"].shape == (frames, 36) and z["sphere/command"].shape == (frames, 2, 3)
        assert z["arrow/force"].shape == (frames, 3, 6)
    import matplotlib.image

    assert matplotlib.image.imread(plots / "001_stand_half.png").shape[2] in (3, 4)
