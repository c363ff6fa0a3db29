"""Procedural IK motions: deterministic by seed, inside joint limits, feet planted, smooth."""

import numpy as np
import pytest

from ceer_envs.motion import G1Kinematics
from ceer_envs.motion.procedural import (
    GENERATOR_VERSION,
    JOINT_SPEED_MAX_RAD_S,
    ProceduralGenerator,
    generator_version,
    is_balanced,
    min_jerk,
    stoop_weight,
)
from ceer_envs.motion.quality import clip_quality


@pytest.fixture(scope="module")
def gen():
    return ProceduralGenerator(G1Kinematics.shared())


@pytest.fixture(scope="module")
def clip(gen):
    return gen.generate(12.0, seed=7)


def test_min_jerk_profile():
    s = np.array([0.0, 0.5, 1.0, 1.5])
    np.testing.assert_allclose(min_jerk(s), [0.0, 0.5, 1.0, 1.0])
    # zero velocity at both ends: derivative 30 s^2 (1 - s)^2
    eps = 1e-6
    assert (min_jerk(np.array([eps])) - min_jerk(np.array([0.0])))[0] / eps < 1e-9


def test_deterministic_by_seed(gen, clip):
    again = gen.generate(12.0, seed=7)
    np.testing.assert_array_equal(again.joint_pos, clip.joint_pos)
    np.testing.assert_array_equal(again.body_pos_w, clip.body_pos_w)
    other = gen.generate(12.0, seed=8)
    assert other.num_frames != clip.num_frames or not np.array_equal(other.joint_pos, clip.joint_pos)


def test_inside_joint_limits_and_valid(gen, clip):
    rng = gen.model.jnt_range[1:]
    assert (clip.joint_pos >= rng[:, 0]).all() and (clip.joint_pos <= rng[:, 1]).all()
    clip.validate()
    assert clip.duration_s >= 12.0 and clip.fps == 50.0


def test_feet_planted_and_smooth(clip):
    q, voxels = clip_quality(clip)
    assert q.joint_limit_violations == 0
    assert q.foot_skating_cm_s < 1.0  # stance feet do not slide
    assert q.ground_penetration_cm < 0.5
    assert np.abs(clip.joint_vel).max() <= JOINT_SPEED_MAX_RAD_S + 1e-6  # no IK chatter
    assert len(voxels) > 10
    assert generator_version(clip) == GENERATOR_VERSION


def test_joint_speed_cap_smooths_an_ik_solution_jump(gen):
    """Seed 0 (the library's procedural_s0_000) jumps between IK solutions at 22.7 s: without
    the cap the hip pitch moved at 13.4 rad/s and the pelvis at 3.6 m/s."""
    c = gen.generate(23.5, seed=0)
    assert np.abs(c.joint_vel).max() <= JOINT_SPEED_MAX_RAD_S + 1e-6
    assert np.linalg.norm(c.body_lin_vel_w[:, 0], axis=-1).max() < 2.0


def test_generate_remakes_clips_of_another_generator_version(tmp_path, monkeypatch, gen):
    import argparse

    from ceer_envs.motion import load_motion, save_motion
    from ceer_envs.motion.cli import cmd_generate

    monkeypatch.setenv("CEER_CACHE_DIR", str(tmp_path))
    args = argparse.Namespace(minutes=0.1, clip_s=6.0, seed=3, force=False)
    cmd_generate(args)
    path = tmp_path / "motions" / "procedural" / "procedural_s3_000.npz"
    made = load_motion(path)
    assert generator_version(made) == GENERATOR_VERSION
    stamp = path.stat().st_mtime_ns
    cmd_generate(args)  # up to date: kept
    assert path.stat().st_mtime_ns == stamp
    made.extras.pop("generator_version")  # as version 1 wrote it
    save_motion(made, path)
    assert generator_version(load_motion(path)) == 1
    cmd_generate(args)
    assert generator_version(load_motion(path)) == GENERATOR_VERSION
    # --balanced remakes unbalanced clips, and without it balanced ones are remade plain
    cmd_generate(argparse.Namespace(**vars(args), balanced=True))
    assert is_balanced(load_motion(path))
    cmd_generate(args)
    assert not is_balanced(load_motion(path))


def test_balanced_clips_keep_the_zmp_over_the_feet(gen):
    """Seed 0's first 12 s: unbalanced, its LIPM ZMP leaves the support polygon in 17 % of the
    frames (5th percentile 11 cm outside); balanced, in none, with the same timing."""
    plain = gen.generate(12.0, seed=0)
    bal = ProceduralGenerator(gen.kin, balanced=True).generate(12.0, seed=0)
    assert bal.num_frames == plain.num_frames  # the seeded targets are the same
    assert is_balanced(bal) and not is_balanced(plain)
    q_plain, _ = clip_quality(plain)
    q_bal, _ = clip_quality(bal)
    assert q_plain.zmp_outside_fraction > 0.1 and q_plain.zmp_margin_p5_cm < -5.0
    assert q_bal.zmp_outside_fraction < 0.01 and q_bal.zmp_margin_p5_cm > 2.0
    # and it is still a clean clip: planted feet, no penetration, capped speeds, upright pelvis
    assert q_bal.foot_skating_cm_s < 1.0 and q_bal.ground_penetration_cm < 0.5
    assert q_bal.joint_limit_violations == 0
    assert np.abs(bal.joint_vel).max() <= JOINT_SPEED_MAX_RAD_S + 1e-6
    from ceer_envs import math_np

    tilt = np.linalg.norm(math_np.quat_to_rotvec(bal.body_quat_w[:, 0])[:, :2], axis=1)
    assert tilt.max() < 0.3


def test_stoop_segments_bend_to_the_floor_like_the_human_box_pick_ups(gen):
    """Mostly stoops (weight 0.9), 8 s of seed 3: the hips flex past -2.0 rad (-2.22) with the pelvis near 0.5 m
    (the human box pick-ups: -2.0 to -2.2 rad at 0.48-0.57 m), the hands reach under 0.35 m,
    and the clip stays clean: planted feet, inside the limits, capped joint speeds."""
    from ceer_robots.g1 import JOINT_NAMES

    c = ProceduralGenerator(gen.kin, stoop_weight=0.9).generate(8.0, seed=3)
    assert stoop_weight(c) == pytest.approx(0.9)
    hips = c.joint_pos[:, [JOINT_NAMES.index(f"{s}_hip_pitch_joint") for s in ("left", "right")]]
    assert hips.min() < -2.0
    assert 0.45 < c.root_pos_w[:, 2].min() < 0.62
    hands = c.body_pos_w[:, [c.body_index(f"{s}_wrist_yaw_link") for s in ("left", "right")], 2]
    assert hands.max(axis=1).min() < 0.35  # both hands low at once, as around a box
    q, _ = clip_quality(c)
    assert q.joint_limit_violations == 0 and q.foot_skating_cm_s < 1.0 and q.ground_penetration_cm < 0.5
    assert np.abs(c.joint_vel).max() <= JOINT_SPEED_MAX_RAD_S + 1e-6
    # without stoops (the default) the same seed never bends that far
    plain = gen.generate(8.0, seed=3)
    assert stoop_weight(plain) == 0.0
    assert plain.joint_pos[:, JOINT_NAMES.index("left_hip_pitch_joint")].min() > -1.8


def test_stoop_weight_must_be_a_probability(gen):
    for bad in (-0.1, 1.0, 2.0):
        with pytest.raises(ValueError, match="stoop_weight"):
            ProceduralGenerator(gen.kin, stoop_weight=bad)


def test_generate_stoops_writes_its_own_folder(tmp_path, monkeypatch):
    """``--stoops`` clips go to procedural_stoop/ (no manifest lists it), the plain ones stay."""
    import argparse

    from ceer_envs.motion import load_motion
    from ceer_envs.motion.cli import cmd_generate
    from ceer_envs.motion.procedural import STOOPS_CLI_WEIGHT

    monkeypatch.setenv("CEER_CACHE_DIR", str(tmp_path))
    args = dict(minutes=0.1, clip_s=6.0, seed=3, force=False)
    cmd_generate(argparse.Namespace(**args))
    cmd_generate(argparse.Namespace(**args, stoops=True))
    plain = load_motion(tmp_path / "motions/procedural/procedural_s3_000.npz")
    stoop = load_motion(tmp_path / "motions/procedural_stoop/procedural_stoop_s3_000.npz")
    assert stoop_weight(plain) == 0.0 and stoop_weight(stoop) == pytest.approx(STOOPS_CLI_WEIGHT)
    assert stoop.name == "procedural_stoop_s3_000"
    assert sorted(p.name for p in (tmp_path / "motions").iterdir()) == ["procedural", "procedural_stoop"]


def test_generate_folder_names_the_folder_and_the_clips(tmp_path, monkeypatch, capsys):
    """``--folder procedural_more`` writes procedural_more/procedural_more_s3_000.npz (plain clips, same
    motion as procedural/'s); a path or ``--stoops`` into the manifest's procedural/ is refused, writing nothing."""
    import argparse

    import numpy as np

    from ceer_envs.motion import load_motion
    from ceer_envs.motion.cli import cmd_generate

    monkeypatch.setenv("CEER_CACHE_DIR", str(tmp_path))
    args = dict(minutes=0.1, clip_s=6.0, seed=3, force=False)
    assert cmd_generate(argparse.Namespace(**args, folder="procedural_more")) == 0
    assert cmd_generate(argparse.Namespace(**args)) == 0
    more = load_motion(tmp_path / "motions/procedural_more/procedural_more_s3_000.npz")
    plain = load_motion(tmp_path / "motions/procedural/procedural_s3_000.npz")
    assert more.name == "procedural_more_s3_000" and stoop_weight(more) == 0.0
    np.testing.assert_allclose(more.joint_pos, plain.joint_pos, atol=1e-9)
    for bad in ("../elsewhere", "a/b"):
        assert cmd_generate(argparse.Namespace(**args, folder=bad)) == 2
        assert "--folder" in capsys.readouterr().err
    assert cmd_generate(argparse.Namespace(**args, stoops=True, folder="procedural")) == 2
    assert "manifest" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "motions").iterdir()) == ["procedural", "procedural_more"]
    assert [p.name for p in (tmp_path / "motions/procedural").iterdir()] == ["procedural_s3_000.npz"]


@pytest.mark.parametrize("kind", ["wipe", "write", "hold_squat", "stand_reach"])
def test_task_segments_do_what_they_say(gen, kind):
    """``--tasks`` clips (the student's unseen evaluation set): a wipe goes back and forth, writing
    stays in a whiteboard's plane at chest height, a hold goes down into a squat and back up, a
    standing reach keeps the pelvis up."""
    from ceer_envs.motion.procedural import WIPE, WRITE, is_tasks

    tasks = ProceduralGenerator(gen.kin, tasks=True)
    tasks.segment_weights = {kind: 1.0}  # one kind only
    clip = tasks.generate(8.0, seed=3)
    assert is_tasks(clip) and clip.validate() is clip
    pelvis_z = clip.root_pos_w[:, 2]
    hands = np.stack([clip.body_pos_w[:, clip.body_index(b)] for b in ("left_wrist_yaw_link",
                                                                        "right_wrist_yaw_link")], axis=1)
    if kind == "hold_squat":
        assert pelvis_z.min() < 0.67 and pelvis_z[-1] > 0.70
    elif kind == "stand_reach":
        assert pelvis_z[10:].min() > 0.68
    else:
        worker = int(np.argmax(hands[:, :, 2].max(axis=0)))  # the working hand is the higher one
        if kind == "write":
            assert hands[-1, worker, 2] > WRITE["z"][0] - 0.1  # up at the board
        else:
            lo, hi = WIPE["z"]
            z = hands[len(hands) // 2:, worker, 2]
            assert lo - 0.1 < z.mean() < hi + 0.1
            xy = hands[len(hands) // 3:, worker, :2] - hands[len(hands) // 3:, worker, :2].mean(axis=0)
            axis = np.argmax(xy.std(axis=0))
            reversals = np.sum(np.diff(np.sign(np.diff(xy[:, axis]))) != 0)
            assert xy[:, axis].max() - xy[:, axis].min() > 0.08 and reversals >= 3


def test_task_clips_are_no_stoop_clips():
    with pytest.raises(ValueError, match="take no stoops"):
        ProceduralGenerator(tasks=True, stoop_weight=0.2)
