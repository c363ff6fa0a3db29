"""Balance of reference motions: LIPM planning and ZMP, support polygons, on hand-worked numbers."""

import numpy as np
import pytest

from ceer_envs.motion.balance import (
    GRAVITY_M_S2,
    convex_hull,
    lipm_com_from_zmp,
    signed_distance_in_polygon,
    support_margin_m,
    zmp_from_com,
)
from ceer_envs.motion.kinematics import G1Kinematics

DT = 0.02


def test_lipm_of_a_still_zmp_is_still():
    p = np.tile([0.3, -0.1], (200, 1))
    np.testing.assert_allclose(lipm_com_from_zmp(p, DT, 0.7), p, atol=1e-12)


def test_lipm_step_response_is_the_bounded_pendulum_solution():
    """ZMP stepping from 0 to d at t = 0: the bounded solution of c'' = w^2 (c - p) is
    c = (d / 2) e^{w t} before the step and d (1 - e^{-w t} / 2) after it."""
    z, d = 0.7, 0.1
    w = np.sqrt(GRAVITY_M_S2 / z)
    t = (np.arange(600) - 300) * DT
    p = np.zeros((600, 2))
    p[t >= 0, 0] = d
    c = lipm_com_from_zmp(p, DT, z)[:, 0]
    want = np.where(t < 0, 0.5 * d * np.exp(w * t), d * (1 - 0.5 * np.exp(-w * t)))
    # the sampled step sits half a sample from its continuous edge: error ~ d w dt / 4
    assert np.abs(c - want).max() < d * w * DT / 2
    assert c[300] == pytest.approx(0.5 * d, abs=d * w * DT)  # halfway at the step
    np.testing.assert_allclose(c[:, None] * 0, lipm_com_from_zmp(p, DT, z)[:, 1:])  # y untouched


def test_zmp_of_the_planned_com_is_the_planned_zmp():
    """The LIPM path's own ZMP (with the same height) gives back a smooth ZMP path."""
    z = 0.7
    t = np.arange(500) * DT
    p = np.stack([0.1 * np.sin(2 * np.pi * 0.4 * t), 0.05 * np.cos(2 * np.pi * 0.3 * t)], 1)
    c = lipm_com_from_zmp(p, DT, z)
    back = zmp_from_com(np.concatenate((c, np.full((500, 1), z)), 1), DT)
    np.testing.assert_allclose(back[100:-100], p[100:-100], atol=1e-3)
    # and the CoM swings less than the ZMP (a low-pass filter)
    assert np.abs(c[100:-100, 0]).max() < 0.1


def test_lipm_rejects_bad_input():
    with pytest.raises(ValueError, match="shape"):
        lipm_com_from_zmp(np.zeros((5, 3)), DT, 0.7)
    with pytest.raises(ValueError, match="positive"):
        lipm_com_from_zmp(np.zeros((5, 2)), DT, 0.0)


def test_signed_distance_in_a_square():
    sq = convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
    assert len(sq) == 4  # the inner point is dropped
    assert signed_distance_in_polygon(sq, np.array([0.5, 0.5])) == pytest.approx(0.5)
    assert signed_distance_in_polygon(sq, np.array([0.9, 0.5])) == pytest.approx(0.1)
    assert signed_distance_in_polygon(sq, np.array([1.3, 0.5])) == pytest.approx(-0.3)
    assert signed_distance_in_polygon(sq, np.array([2.0, 2.0])) == pytest.approx(-np.sqrt(2))  # to a corner
    seg = convex_hull(np.array([[0, 0], [1, 0]]))
    assert signed_distance_in_polygon(seg, np.array([0.5, 0.2])) == pytest.approx(-0.2)


def test_standing_still_keeps_the_zmp_at_the_com_and_inside_the_feet():
    """The stand keyframe, held: ZMP = CoM; the CoM lies between the feet, a few cm in."""
    from ceer_envs.motion.procedural import ProceduralGenerator

    kin = G1Kinematics.shared()
    q = kin.model.key("stand").qpos
    clip = kin.clip_from_root_and_joints(50.0, np.tile(q[:3], (20, 1)), np.tile(q[3:7], (20, 1)),
                                         np.tile(q[7:], (20, 1)))
    com, ends, lowest = kin.com_and_feet(clip)
    margin = support_margin_m(clip, kin)
    assert all((low < 0.02).all() for low in lowest.values())  # both feet down
    np.testing.assert_allclose(zmp_from_com(com, DT), com[:, :2], atol=1e-12)
    # hand-worked from the foot capsules: the support polygon spans x in [-0.064, 0.142] m of
    # each ankle; the CoM's distance to its nearest edge is then its margin
    ankle_x = clip.body_pos_w[0, clip.body_index("left_ankle_roll_link"), 0]
    to_back, to_front = com[0, 0] - (ankle_x - 0.064), (ankle_x + 0.142) - com[0, 0]
    assert margin[0] == pytest.approx(min(to_back, to_front), abs=2e-3)
    assert margin.min() > 0.03
    assert ProceduralGenerator(kin).foot_center_b == pytest.approx([0.039, 0.0], abs=1e-3)


def test_inspect_reports_the_zmp_balance(tmp_path, capsys):
    """``ceer-motions inspect --json``: a held stand is balanced in every frame, with the margin
    of the CoM to the feet's front or back edge."""
    import argparse
    import json

    from ceer_envs.motion import save_motion
    from ceer_envs.motion.cli import cmd_inspect

    kin = G1Kinematics.shared()
    q = kin.model.key("stand").qpos
    clip = kin.clip_from_root_and_joints(50.0, np.tile(q[:3], (30, 1)), np.tile(q[3:7], (30, 1)),
                                         np.tile(q[7:], (30, 1)), name="stand_still")
    path = save_motion(clip, tmp_path / "stand_still.npz")
    out = tmp_path / "report.json"
    assert cmd_inspect(argparse.Namespace(paths=[path], json=out)) == 0
    row = json.loads(out.read_text())["clips"][0]
    assert row["zmp_outside_fraction"] == 0.0
    assert row["zmp_margin_p5_cm"] == pytest.approx(100 * support_margin_m(clip, kin)[0], abs=0.05)
    assert "ZMP outside support" in capsys.readouterr().out
    assert not list(tmp_path.glob(".*.tmp*"))  # written atomically, nothing left behind
