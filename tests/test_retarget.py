"""Human motion: BVH forward kinematics, retargeting to the G1, contact clean-up, sdist assets."""

import hashlib
import io
import tarfile

import numpy as np
import pytest

from ceer_envs.motion import G1Kinematics
from ceer_envs.motion.bvh import bvh_positions, read_bvh
from ceer_envs.motion.human_sources import cut
from ceer_envs.motion.quality import clip_quality
from ceer_envs.motion.retarget import Retargeter, Skeleton, pin_stance, stance_masks
from ceer_robots import assets
from ceer_robots.g1 import EE_SITES

TINY_BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Child
  {
    OFFSET 0 0 10
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.033333
0 100 0 0 0 0 0 0 0
0 100 0 0 90 0 0 0 0
"""


def test_bvh_forward_kinematics_hand_worked(tmp_path):
    path = tmp_path / "tiny.bvh"
    path.write_text(TINY_BVH)
    bvh = read_bvh(path)
    assert bvh.names == ["Hips", "Child"] and bvh.parents == [-1, 0]
    assert bvh.fps == pytest.approx(30.0, rel=1e-4)
    p = bvh_positions(bvh)
    # frame 0: child 10 cm along +z (y-up) -> z-up metres: (x, -z, y) = (0, -0.1, 1.0)
    np.testing.assert_allclose(p[0], [[0, 0, 1.0], [0, -0.1, 1.0]], atol=1e-12)
    # frame 1: root turned 90 deg about y maps (0, 0, 10) to (10, 0, 0) -> (0.1, 0, 1.0)
    np.testing.assert_allclose(p[1], [[0, 0, 1.0], [0.1, 0, 1.0]], atol=1e-12)


def test_stance_pinning():
    ankles = np.zeros((6, 2, 3))
    ankles[:, 0, 0] = [0.0, 0.001, 0.002, 0.5, 1.0, 1.5]  # left: slow for 3 frames, then fast
    ankles[:, 1, 2] = [0.0, 0.0, 0.3, 0.3, 0.0, 0.0]  # right: lifted in the middle
    stance = stance_masks(ankles, 0.02)
    assert stance[:, 0].tolist()[:2] == [True, True] and not stance[4:, 0].any()
    assert stance[0, 1] and stance[5, 1] and not stance[2, 1]
    pinned = pin_stance(ankles[:, 0], np.array([True, True, True, False, False, False]))
    np.testing.assert_allclose(pinned[:3, 0], 0.001)
    np.testing.assert_allclose(pinned[3:, 0], ankles[3:, 0, 0])


G1_AS_HUMAN = Skeleton(
    "g1", ("pelvis", "left_hip_roll_link", "right_hip_roll_link", "left_knee_link", "right_knee_link",
           "left_ankle_roll_link", "right_ankle_roll_link", "left_shoulder_roll_link", "right_shoulder_roll_link",
           "left_elbow_link", "right_elbow_link", "left_ee", "right_ee"),
    "pelvis", ("left_hip_roll_link", "right_hip_roll_link"), ("left_knee_link", "right_knee_link"),
    ("left_ankle_roll_link", "right_ankle_roll_link"), ("left_shoulder_roll_link", "right_shoulder_roll_link"),
    ("left_elbow_link", "right_elbow_link"), ("left_ee", "right_ee"),
)


def _g1_motion_keypoints(kin):
    """A 3 s procedural G1 motion and its G1_AS_HUMAN keypoints (T, J, 3)."""
    from ceer_envs.motion.procedural import ProceduralGenerator

    src = ProceduralGenerator(kin).generate(3.0, seed=3)
    fk = kin.forward(src.root_pos_w, src.root_quat_w, src.joint_pos, sites=(EE_SITES["left"], EE_SITES["right"]))
    names = kin.body_names
    pts = np.stack([fk["body_pos_w"][:, names.index(j)] if j in names else fk["site_pos_w"][j]
                    for j in G1_AS_HUMAN.joints], axis=1)
    return src, pts


def test_retargeting_the_robots_own_motion_recovers_it():
    """Keypoints taken from a G1 motion retarget back onto it: scale 1, small error, clean."""
    kin = G1Kinematics.shared()
    src, pts = _g1_motion_keypoints(kin)
    res = Retargeter(kin).retarget(pts, 50.0, G1_AS_HUMAN, name="self")
    assert res.scale == pytest.approx(1.0, abs=1e-3)  # hip-knee distance varies a little with hip yaw
    assert res.keypoint_error_cm < 3.0
    q, _ = clip_quality(res.clip)
    assert q.joint_limit_violations == 0 and q.ground_penetration_cm < 0.1
    assert np.abs(res.clip.root_pos_w - src.root_pos_w).max() < 0.08


def test_human_proportions_become_the_g1s():
    """A human-like layout of the robot's own motion (pelvis point at hip height, narrower
    hips, shorter torso, longer forearms) retargets to an upright pelvis at the robot's
    height, as LAFAN's and OMOMO's clips need."""
    from ceer_envs import math_np

    kin = G1Kinematics.shared()
    src, pts = _g1_motion_keypoints(kin)
    ix = G1_AS_HUMAN.index
    mid_hip = (pts[:, ix("left_hip_roll_link")] + pts[:, ix("right_hip_roll_link")]) / 2
    pts[:, ix("pelvis")] = mid_hip  # a human's pelvis keypoint sits near hip height
    inward = (pts[:, ix("right_hip_roll_link")] - pts[:, ix("left_hip_roll_link")]) / 0.232  # unit, left to right
    for side, sign in (("left", 1.0), ("right", -1.0)):
        for j in ("hip_roll", "knee", "ankle_roll"):  # 4 cm narrower legs
            pts[:, ix(f"{side}_{j}_link")] += 0.02 * sign * inward
        for j in (f"{side}_shoulder_roll_link", f"{side}_elbow_link", f"{side}_ee"):
            pts[:, ix(j), 2] -= 0.05  # a shorter torso
        pts[:, ix(f"{side}_ee")] += 0.3 * (pts[:, ix(f"{side}_ee")] - pts[:, ix(f"{side}_elbow_link")])  # forearms
    rt = Retargeter(kin)
    targets = rt.proportioned_targets(pts, G1_AS_HUMAN)
    np.testing.assert_allclose(np.linalg.norm(targets[("hips", 0)] - targets[("hips", 1)], axis=1),
                               2 * rt.g1_hip_half_width_m, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(targets[("elbows", 0)] - targets[("wrists", 0)], axis=1).mean(),
                               rt.g1_forearm_m, rtol=0.05)
    np.testing.assert_allclose(targets["pelvis"][:, 2] - mid_hip[:, 2], rt.g1_pelvis_above_hips[2], atol=0.01)
    res = rt.retarget(pts, 50.0, G1_AS_HUMAN, name="human-like")
    tilt = np.degrees(np.arccos(np.clip(-math_np.projected_gravity(res.clip.root_quat_w)[:, 2], -1, 1)))
    assert np.median(tilt) < 10.0
    assert np.abs(res.clip.root_pos_w[:, 2] - src.root_pos_w[:, 2]).max() < 0.06


def test_cut_into_segments(g1_model):
    from ceer_envs.motion.procedural import ProceduralGenerator

    clip = ProceduralGenerator(G1Kinematics.shared()).generate(3.0, seed=1)
    pieces = cut(clip, 1.0, min_s=0.5)
    assert [p.name for p in pieces][:2] == [f"{clip.name}_00", f"{clip.name}_01"]
    assert sum(p.num_frames - 1 for p in pieces) == clip.num_frames - 1  # pieces share their boundary frame
    np.testing.assert_array_equal(pieces[1].joint_pos[0], pieces[0].joint_pos[-1])


def test_sdist_extraction(tmp_path, monkeypatch):
    monkeypatch.setenv(assets.CACHE_DIR_ENV, str(tmp_path / "cache"))
    archive = tmp_path / "pkg-1.0.tar.gz"
    with tarfile.open(archive, "w:gz") as tf:
        for name, data in (("pkg-1.0/data/a.bvh", b"HIERARCHY"), ("pkg-1.0/LICENSE", b"MIT"), ("pkg-1.0/x.py", b"")):
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tf.addfile(info, io.BytesIO(data))
    src = assets.WheelSource("pkg", "pkg==1.0", archive.name, hashlib.sha256(archive.read_bytes()).hexdigest(),
                             "pkg-1.0/data/", "pkg-1.0/LICENSE", "a.bvh", sdist=True)
    target = assets.fetch(src, wheel=archive)
    assert sorted(p.name for p in target.iterdir()) == ["LICENSE", "MANIFEST.json", "a.bvh"]


def _tiny_body_model(path):
    # 3 joints in a chain; each joint's rest position is one vertex (J_regressor = identity)
    v = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.5], [0.0, 0.0, 2.0]])
    np.savez(path, v_template=v, shapedirs=np.zeros((3, 3, 2)), J_regressor=np.eye(3),
             kintree_table=np.array([[-1, 0, 1], [0, 1, 2]]))
    return path


def test_amass_forward_kinematics_hand_worked(tmp_path):
    from ceer_envs.motion.amass import amass_joint_positions, read_body_model

    model = read_body_model(_tiny_body_model(tmp_path / "model.npz"))
    poses = np.zeros((2, 9))
    poses[1, 0] = np.pi / 2  # frame 1: root turned 90 deg about x
    np.savez(tmp_path / "clip.npz", poses=poses, trans=np.array([[0, 0, 0], [1.0, 0, 0]]), betas=np.zeros(2),
             mocap_framerate=np.array(120.0))
    pts, fps = amass_joint_positions(tmp_path / "clip.npz", model)
    assert fps == 120.0
    np.testing.assert_allclose(pts[0], [[0, 0, 1.0], [0, 0, 1.5], [0, 0, 2.0]], atol=1e-12)
    # Rx(90) maps +z offsets to -y: joints at (1, -0.5, 1) and (1, -1, 1)
    np.testing.assert_allclose(pts[1], [[1, 0, 1.0], [1, -0.5, 1.0], [1, -1.0, 1.0]], atol=1e-12)


def test_amass_bad_clip_names_key(tmp_path):
    from ceer_envs.motion.amass import amass_joint_positions, read_body_model
    from ceer_envs.motion.clip import MotionFormatError

    model = read_body_model(_tiny_body_model(tmp_path / "model.npz"))
    np.savez(tmp_path / "bad.npz", poses=np.zeros((2, 6)), trans=np.zeros((2, 3)), betas=np.zeros(2),
             mocap_framerate=np.array(60.0))
    with pytest.raises(MotionFormatError, match="'poses'.*>= 9"):
        amass_joint_positions(tmp_path / "bad.npz", model)


def test_an_unusable_source_file_is_read_once(tmp_path, monkeypatch):
    from ceer_envs.motion import human_sources as hs

    raw = tmp_path / "raw"
    raw.mkdir()
    (raw / "other_skeleton.bvh").write_text("HIERARCHY\n")
    calls = []

    def reader(path):
        calls.append(path)
        raise ValueError(f"{path.name}: not the LAFAN1 skeleton")

    monkeypatch.setattr(hs.assets, "fetch", lambda archive, force=False: raw)
    src = hs.HumanSource("fake", archive=None, license="MIT", pattern="*.bvh", reader=reader, skeleton=None)
    out = tmp_path / "out"
    assert hs.retarget_source(src, out, retargeter=object()) == []
    assert hs.retarget_source(src, out, retargeter=object()) == []
    assert len(calls) == 1 and "not the LAFAN1 skeleton" in (out / "other_skeleton.skipped").read_text()
    hs.retarget_source(src, out, force=True, retargeter=object())
    assert len(calls) == 2
