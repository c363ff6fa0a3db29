"""Actuator gains equal the formulas, on hand-worked numbers."""

import math

import numpy as np
import pytest

from ceer_robots.g1 import JOINT_DRIVES, JOINT_NAMES, actuator_groups, joint_indices, unknown_joints
from ceer_robots.motors import MOTOR_4010, MOTOR_5020, MOTOR_7520_14, MOTOR_7520_22, JointDrive, MotorSpec

W = 2 * math.pi * 10  # 62.8319 rad/s


@pytest.mark.parametrize(
    "motor, armature",
    [
        # 0.139e-4 * (46/18+1)^2 * 4.5^2 = 0.139e-4 * 256 = 3.5584e-3; + 0.017e-4 * 20.25 + 0.169e-4
        (MOTOR_5020, 3.5584e-3 + 3.4425e-5 + 0.169e-4),
        # (4.5 * 70/22)^2 = 205.0103; 0.489e-4*205.0103 + 0.098e-4*(70/22)^2 + 0.533e-4
        (MOTOR_7520_14, 0.489e-4 * 205.01033 + 0.098e-4 * 10.123967 + 0.533e-4),
        # 22.5^2 = 506.25; 0.489e-4*506.25 + 0.109e-4*25 + 0.738e-4 = 0.02510192
        (MOTOR_7520_22, 0.02510192),
        # 25^2 * 0.068e-4 = 0.00425
        (MOTOR_4010, 0.00425),
    ],
)
def test_reflected_inertia(motor, armature):
    assert motor.reflected_inertia_kgm2 == pytest.approx(armature, rel=1e-6)


def test_gains_hand_worked():
    d = JointDrive(MOTOR_5020)
    # kp = 3.609725e-3 * 3947.8418 = 14.25065 ; kd = 4 * 3.609725e-3 * 62.83185 = 0.907222
    assert d.kp == pytest.approx(14.25065, rel=1e-5)
    assert d.kd == pytest.approx(0.907222, rel=1e-5)
    ankle = JointDrive(MOTOR_5020, 2)
    assert ankle.kp == pytest.approx(2 * 14.25065, rel=1e-5)
    assert ankle.effort_limit_nm == 50.0
    assert JointDrive(MOTOR_4010).kp == pytest.approx(0.00425 * W**2, rel=1e-9)


def test_first_gear_must_be_one():
    with pytest.raises(ValueError, match="first gear ratio"):
        MotorSpec("bad", (1e-4, 0, 0), (2.0, 1.0, 1.0), 1.0, 1.0)


def test_effort_limits_by_joint():
    expected = {"left_knee_joint": 139, "left_hip_pitch_joint": 88, "left_hip_roll_joint": 139,
                "left_ankle_pitch_joint": 50, "waist_roll_joint": 50, "waist_yaw_joint": 88,
                "left_elbow_joint": 25, "right_wrist_roll_joint": 25, "right_wrist_yaw_joint": 5}
    for joint, effort in expected.items():
        assert JOINT_DRIVES[joint].effort_limit_nm == effort, joint


def test_model_actuators_follow_drives(g1_model):
    m = g1_model
    assert m.nu == 29
    for i, joint in enumerate(JOINT_NAMES):
        d = JOINT_DRIVES[joint]
        assert m.actuator(i).name == joint
        assert m.actuator_gainprm[i, 0] == pytest.approx(d.kp)
        assert m.actuator_biasprm[i, 1] == pytest.approx(-d.kp)
        assert m.actuator_biasprm[i, 2] == pytest.approx(-d.kd)
        np.testing.assert_allclose(m.actuator_forcerange[i], [-d.effort_limit_nm, d.effort_limit_nm])
        dof = m.jnt_dofadr[m.joint(joint).id]
        assert m.dof_armature[dof] == pytest.approx(d.armature_kgm2)


def test_actuator_groups_partition_joints():
    groups = actuator_groups()
    joined = [j for g in groups for j in g.joints]
    assert sorted(joined) == sorted(JOINT_NAMES) and len(joined) == 29
    assert {g.name for g in groups} == {"7520-14", "7520-22", "2x5020", "5020", "4010"}


def test_joint_names_are_read_as_indices_and_unknown_ones_named_by_field():
    assert joint_indices(("left_hip_pitch_joint", "right_knee_joint", "waist_yaw_joint"), "x") == (0, 9, 12)
    assert joint_indices((), "x") == ()
    assert unknown_joints(["left_knee", "left_knee_joint", "elbow"]) == ["left_knee", "elbow"]
    with pytest.raises(ValueError, match=r"task.held_joints: \['left_elbow'\] are not joints of the G1; expected"):
        joint_indices(["left_knee_joint", "left_elbow"], "task.held_joints")
