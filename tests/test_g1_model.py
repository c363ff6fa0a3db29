"""The project's G1 model: joint order, physics options, frames, collision set, stand pose."""

import mujoco
import numpy as np
import pytest

from ceer_robots.g1 import EE_SITES, JOINT_NAMES, TOOL_OFFSETS_M, CollisionSet, G1Options, compile_g1
from ceer_robots.g1.definition import PALM_SITES

EXPECTED_ORDER = [
    "left_hip_pitch_joint", "left_hip_roll_joint", "left_hip_yaw_joint", "left_knee_joint",
    "left_ankle_pitch_joint", "left_ankle_roll_joint",
    "right_hip_pitch_joint", "right_hip_roll_joint", "right_hip_yaw_joint", "right_knee_joint",
    "right_ankle_pitch_joint", "right_ankle_roll_joint",
    "waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint",
    "left_shoulder_pitch_joint", "left_shoulder_roll_joint", "left_shoulder_yaw_joint", "left_elbow_joint",
    "left_wrist_roll_joint", "left_wrist_pitch_joint", "left_wrist_yaw_joint",
    "right_shoulder_pitch_joint", "right_shoulder_roll_joint", "right_shoulder_yaw_joint", "right_elbow_joint",
    "right_wrist_roll_joint", "right_wrist_pitch_joint", "right_wrist_yaw_joint",
]


def test_joint_order(g1_model):
    assert list(JOINT_NAMES) == EXPECTED_ORDER
    names = [g1_model.joint(i).name for i in range(1, g1_model.njnt)]
    assert names == EXPECTED_ORDER
    assert g1_model.nq == 36 and g1_model.nv == 35
    # qpos address of joint k is 7 + k: the env slices qpos[:, 7:]
    assert [g1_model.jnt_qposadr[i] for i in range(1, g1_model.njnt)] == list(range(7, 36))


def test_physics_options(g1_model):
    assert g1_model.opt.timestep == 0.005
    assert g1_model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def test_stand_key_feet_on_floor(g1_model):
    m = g1_model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("stand").id)
    mujoco.mj_forward(m, d)
    bottoms = []
    for g in range(m.ngeom):
        if "_foot" in m.geom(g).name:
            # capsule: lowest point = centre z - |axis_z| * half length - radius
            axis_z = d.geom_xmat[g].reshape(3, 3)[2, 2]
            bottoms.append(d.geom_xpos[g, 2] - abs(axis_z) * m.geom_size[g, 1] - m.geom_size[g, 0])
    assert len(bottoms) == 14
    assert min(bottoms) == pytest.approx(0.0, abs=1e-9)
    assert d.qpos[7 + 3] == pytest.approx(0.669)  # left knee
    assert d.qpos[7 + 16] == pytest.approx(0.2)  # left shoulder roll
    np.testing.assert_allclose(d.ctrl, d.qpos[7:])


def test_ee_sites_with_tool_offset():
    m0 = compile_g1(G1Options())
    m1 = compile_g1(G1Options(tools=("hook", "pen_holder")))
    d0, d1 = mujoco.MjData(m0), mujoco.MjData(m1)
    mujoco.mj_forward(m0, d0)
    mujoco.mj_forward(m1, d1)
    for side, tool in (("left", "hook"), ("right", "pen_holder")):
        palm = m0.site(PALM_SITES[side]).id
        np.testing.assert_allclose(d0.site_xpos[m0.site(EE_SITES[side]).id], d0.site_xpos[palm], atol=1e-12)
        rot = d1.site_xmat[m1.site(PALM_SITES[side]).id].reshape(3, 3)
        expected = d1.site_xpos[m1.site(PALM_SITES[side]).id] + rot @ np.array(TOOL_OFFSETS_M[tool])
        np.testing.assert_allclose(d1.site_xpos[m1.site(EE_SITES[side]).id], expected, atol=1e-12)
    with pytest.raises(ValueError, match="unknown tool"):
        compile_g1(G1Options(tools=("spoon", "none")))


def _contact_pairs(model, settle_steps=400):
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key("stand").id)
    pairs = set()
    for _ in range(settle_steps):  # the robot falls over: every body gets near the floor
        mujoco.mj_step(model, d)
        for i in range(d.ncon):
            g = sorted((model.geom(d.contact[i].geom1).name, model.geom(d.contact[i].geom2).name))
            pairs.add(tuple(g))
    return pairs


def test_training_collision_set_is_feet_floor(g1_model):
    pairs = _contact_pairs(g1_model)
    assert pairs, "the feet must touch the floor"
    for a, b in pairs:
        assert "floor" in (a, b)
        other = b if a == "floor" else a
        assert "_foot" in other, other


def test_body_floor_option_adds_body_contacts():
    model = compile_g1(G1Options(collision=CollisionSet(body_floor=True)))
    others = {b if a == "floor" else a for a, b in _contact_pairs(model)}
    assert any("_foot" not in name for name in others)


def test_visual_model_keeps_meshes():
    assert compile_g1(G1Options(visual=True)).nmesh > 0
    assert compile_g1(G1Options()).nmesh == 0
