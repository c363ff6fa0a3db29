"""The EE-root command: hand-worked values, clip extraction, command files."""

import numpy as np
import pytest

from ceer_envs import math_np
from ceer_envs.command import (
    COLUMNS,
    CommandFileError,
    EERootCommand,
    commands_from_clip,
    ee_root_command,
    read_command_csv,
    write_command_csv,
)
from ceer_envs.motion import G1Kinematics
from ceer_robots.g1 import EE_SITES


def test_hand_worked_command():
    yaw90 = math_np.quat_from_yaw(np.array([np.pi / 2]))
    cmd = ee_root_command(
        target_root_pos_w=np.array([[1.0, 3.0, 0.75]]), target_root_quat_w=yaw90,
        hand_pos_w=np.array([[[0.8, 3.3, 0.9], [1.1, 2.9, 0.75]]]),
        hand_quat_w=np.array([[[1.0, 0, 0, 0], yaw90[0]]]),
        current_root_pos_w=np.array([[1.0, 2.0, 0.7]]), current_root_quat_w=yaw90,
    )[0]
    # root: world delta (0, 1) seen from a heading of +90 deg is straight ahead (1, 0)
    np.testing.assert_allclose(cmd[0:4], [1.0, 0.0, 0.75, 0.0], atol=1e-12)
    # left hand: world offset (-0.2, 0.3, 0.15) -> heading frame (0.3, 0.2, 0.15); identity -> -90 deg about z
    np.testing.assert_allclose(cmd[4:10], [0.3, 0.2, 0.15, 0, 0, -np.pi / 2], atol=1e-12)
    # right hand: world offset (0.1, -0.1, 0) -> (-0.1, -0.1, 0); same heading as the root -> zero rotation
    np.testing.assert_allclose(cmd[10:16], [-0.1, -0.1, 0.0, 0, 0, 0], atol=1e-12)


def test_yaw_is_wrapped():
    q = lambda y: math_np.quat_from_yaw(np.array([y]))  # noqa: E731
    zeros = np.zeros((1, 2, 3))
    hands = np.tile([1.0, 0, 0, 0], (1, 2, 1))
    cmd = ee_root_command(np.zeros((1, 3)), q(3.0), zeros, hands, np.zeros((1, 3)), q(-3.0))
    assert cmd[0, 3] == pytest.approx(6.0 - 2 * np.pi)


def test_dataclass_round_trip():
    values = np.arange(16, dtype=float)
    c = EERootCommand.from_array(values)
    assert c.root_yaw == 3.0 and c.right_rz == 15.0
    np.testing.assert_array_equal(c.to_array(), values)
    with pytest.raises(ValueError, match="expected 16 values, got 15"):
        EERootCommand.from_array(values[:15])


def test_commands_from_walking_clip():
    kin = G1Kinematics.shared()
    frames, fps = 10, 50.0
    t = np.arange(frames) / fps
    root_pos = np.stack([1.0 * t, np.zeros(frames), np.full(frames, 0.76)], axis=1)  # 1 m/s along x
    root_quat = np.tile([1.0, 0, 0, 0], (frames, 1))
    joints = np.tile(kin.model.key("stand").qpos[7:], (frames, 1))
    clip = kin.clip_from_root_and_joints(fps, root_pos, root_quat, joints)
    cmd = commands_from_clip(clip, kin)
    assert cmd.shape == (frames, 16)
    np.testing.assert_allclose(cmd[0, 0:2], 0.0, atol=1e-12)  # frame 0 is its own current frame
    np.testing.assert_allclose(cmd[1:, 0], 0.02, atol=1e-12)  # 1 m/s * 20 ms
    np.testing.assert_allclose(cmd[:, 2], 0.76)
    fk = kin.forward(root_pos, root_quat, joints, sites=(EE_SITES["left"],))
    np.testing.assert_allclose(cmd[:, 4:7], fk["site_pos_w"][EE_SITES["left"]] - root_pos, atol=1e-12)
    # the stand pose is left-right symmetric: the hands mirror in y (the vendor model to 0.01 mm)
    np.testing.assert_allclose(cmd[:, 5], -cmd[:, 11], atol=1e-4)


def test_command_csv_round_trip(tmp_path):
    t = np.arange(5) * 0.02
    cmds = np.random.default_rng(0).normal(size=(5, 16))
    path = write_command_csv(tmp_path / "c.csv", t, cmds)
    assert path.read_text().splitlines()[0] == "t," + ",".join(COLUMNS)
    t2, c2 = read_command_csv(path)
    np.testing.assert_allclose(t2, t)
    np.testing.assert_allclose(c2, cmds, rtol=1e-8)


@pytest.mark.parametrize("text, message", [
    ("t,root_x\n0,1\n", "header lacks columns"),
    ("t," + ",".join(COLUMNS) + "\n0," + ",".join(["1"] * 15) + ",x\n", "row 2, column 'right_rz': expected a number"),
    ("t," + ",".join(COLUMNS) + "\n0," + ",".join(["1"] * 16) + "\n0," + ",".join(["1"] * 16) + "\n",
     "strictly increasing"),
    ("", "empty file"),
])
def test_bad_command_files(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(CommandFileError, match=message) as err:
        read_command_csv(path)
    assert str(path) in str(err.value)
