"""Terms of the motion-tracking (teacher) task: observations, rewards, terminations.

They read the ``motion`` component (anchored reference targets) and the ``forces``
component (external forces and impedance targets). Frames: ``_w`` world, ``_h`` the
robot's heading frame (yaw of the pelvis only, origin at the pelvis).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np
from ceer_envs.command import ROOT_HORIZON_S, ee_root_command, root_motion_h
from ceer_envs.mdp import state
from ceer_envs.mdp.forces import POINT_NAMES

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv

TRACKED_BODIES = (
    "pelvis", "left_hip_roll_link", "left_knee_link", "left_ankle_roll_link",
    "right_hip_roll_link", "right_knee_link", "right_ankle_roll_link", "torso_link",
    "left_shoulder_roll_link", "left_elbow_link", "left_wrist_yaw_link",
    "right_shoulder_roll_link", "right_elbow_link", "right_wrist_yaw_link",
)
FEET_BODIES = ("left_ankle_roll_link", "right_ankle_roll_link")


def _ids(env: CeerVectorEnv, names: tuple[str, ...]) -> np.ndarray:
    """Indices into the (N, B, ...) body arrays (world excluded)."""
    return np.array([env.model.body(n).id - 1 for n in names])


# --------------------------------------------------------------------- observations
def ref_joint_pos(env: CeerVectorEnv) -> np.ndarray:
    """Reference joint positions relative to the default pose (rad). Shape: (N, 29)"""
    return env.components["motion"].frame.joint_pos - env.default_joint_pos


def ref_joint_vel(env: CeerVectorEnv) -> np.ndarray:
    return env.components["motion"].frame.joint_vel


def ref_root_lin_vel_h(env: CeerVectorEnv) -> np.ndarray:
    """The reference pelvis's linear velocity in the robot's heading frame (m/s): how fast the
    reference travels, which the anchored position targets cannot say. Shape: (N, 3)"""
    return state.to_heading(env, env.components["motion"].body_lin_vel_target_w[:, 0])


def ref_root_ang_vel_h(env: CeerVectorEnv) -> np.ndarray:
    """The reference pelvis's angular velocity in the robot's heading frame (rad/s); its z is the
    reference's turning rate. Shape: (N, 3)"""
    return state.to_heading(env, env.components["motion"].body_ang_vel_target_w[:, 0])


def root_target_h(env: CeerVectorEnv) -> np.ndarray:
    """The root target relative to the robot's pelvis: x, y in the heading frame (m) and the
    heading difference (rad, wrapped). Zero while the robot keeps up with the clip. Shape: (N, 3)"""
    m = env.components["motion"]
    out = state.to_heading(env, m.root_target_pos_w - state.root_pos_w(env))
    out[:, 2] = math_np.wrap_angle(m.root_target_yaw - math_np.yaw_from_quat(state.root_quat_w(env)))
    return out


def anchor_pos_error_h(env: CeerVectorEnv) -> np.ndarray:
    """Reference pelvis minus robot pelvis, heading frame (m). Shape: (N, 3)"""
    m = env.components["motion"]
    return state.to_heading(env, m.body_pos_target_w[:, 0] - state.root_pos_w(env))


def anchor_rot_error(env: CeerVectorEnv) -> np.ndarray:
    """Rotation vector of robot pelvis^-1 * reference pelvis (rad). Shape: (N, 3)"""
    m = env.components["motion"]
    return math_np.quat_to_rotvec(math_np.quat_mul(math_np.quat_conj(state.root_quat_w(env)),
                                                   m.body_quat_target_w[:, 0]))


def external_force_h(env: CeerVectorEnv) -> np.ndarray:
    """f_ext at (left hand, right hand, torso), heading frame (N). Shape: (N, 9)"""
    return state.to_heading(env, env.components["forces"].force_w).reshape(env.num_envs, -1)


def impedance_pos_h(env: CeerVectorEnv) -> np.ndarray:
    """x_imp of the three points relative to the pelvis, heading frame (m). Shape: (N, 9)"""
    f = env.components["forces"]
    return state.to_heading(env, f.x_imp_w - state.root_pos_w(env)[:, None]).reshape(env.num_envs, -1)


def impedance_vel_h(env: CeerVectorEnv) -> np.ndarray:
    f = env.components["forces"]
    return state.to_heading(env, f.v_imp_w).reshape(env.num_envs, -1)


def ee_pos_error_h(env: CeerVectorEnv) -> np.ndarray:
    """x_imp minus the robot's point, heading frame (m). Shape: (N, 9)"""
    f = env.components["forces"]
    return state.to_heading(env, f.x_imp_w - f.point_pos_w(env)).reshape(env.num_envs, -1)


def command_ee(env: CeerVectorEnv) -> np.ndarray:
    """The 16-D EE-root command of the reference (``ceer_envs.command``): where the root target
    will be ``ROOT_HORIZON_S`` from now relative to the robot's pelvis (heading frame), the
    reference pelvis height, and the reference hands in the anchored pelvis's heading frame (the
    robot's heading). While the robot keeps up with the clip, the root part is the clip's own
    pelvis motion over the horizon, as :func:`ceer_envs.command.commands_from_clip` gives it; a
    lag adds to it. Hand orientations are the wrist-yaw bodies' (the EE sites carry no rotation
    of their own)."""
    m, f = env.components["motion"], env.components["forces"]
    hand_quat = np.stack([m.body_quat_target_w[:, b] for b in f.body_ids[:2] - 1], axis=1)
    future_pos, future_yaw = m.future_root_target(ROOT_HORIZON_S)
    motion = root_motion_h(state.root_pos_w(env), state.root_quat_w(env), future_pos,
                           math_np.quat_from_yaw(future_yaw))
    return ee_root_command(m.body_pos_target_w[:, 0], m.body_quat_target_w[:, 0], motion, f.x_ref_w[:, :2], hand_quat)


# -------------------------------------------------------------------------- rewards
def ee_impedance_exp(env: CeerVectorEnv, sigma_m: float = 0.1) -> np.ndarray:
    """Mean over both hands of exp(-|x_ee - x_imp|^2 / sigma^2)."""
    f = env.components["forces"]
    err = np.sum((f.point_pos_w(env)[:, :2] - f.x_imp_w[:, :2]) ** 2, axis=-1)
    return np.mean(np.exp(-err / sigma_m**2), axis=1)


def ee_rot_exp(env: CeerVectorEnv, sigma_rad: float = 0.5) -> np.ndarray:
    """Mean over both hands of exp(-angle^2 / sigma^2), the angle between the hand (wrist-yaw body)
    and the reference hand's anchored orientation: the orientation half of EE pose tracking."""
    m, f = env.components["motion"], env.components["forces"]
    hands = f.body_ids[:2] - 1
    rel = math_np.quat_mul(math_np.quat_conj(state.body_quat_w(env)[:, hands]), m.body_quat_target_w[:, hands])
    return np.mean(np.exp(-np.sum(math_np.quat_to_rotvec(rel) ** 2, axis=-1) / sigma_rad**2), axis=1)


def force_excess(env: CeerVectorEnv, safe_n: float = 20.0, points: tuple[int, ...] = (0, 1, 2)) -> np.ndarray:
    """Spring force beyond a safety threshold, summed over the push points ``points`` (indices
    into left hand, right hand, torso) (N): the robot resisted.

    The spring is the uncapped k (anchor - point), so the penalty grows as long as the anchor
    drifts on and the point does not follow it."""
    f = env.components["forces"]
    return np.sum(np.maximum(0.0, np.linalg.norm(f.spring_w[:, list(points)], axis=-1) - safe_n), axis=1)


def support_relative_error_xy(point_w: np.ndarray, feet_w: np.ndarray, target_w: np.ndarray,
                              feet_target_w: np.ndarray) -> np.ndarray:
    """Horizontal offset of a point from the feet's midpoint, minus its target's offset from
    the target feet's midpoint (m). Shapes (N, 3), (N, 2, 3), (N, 3), (N, 2, 3) -> (N, 2)"""
    return ((point_w[:, :2] - feet_w[:, :, :2].mean(axis=1))
            - (target_w[:, :2] - feet_target_w[:, :, :2].mean(axis=1)))


def torso_support_impedance_exp(env: CeerVectorEnv, sigma_m: float = 0.15) -> np.ndarray:
    """exp(-|e|^2 / sigma^2), e: the torso point's horizontal offset from the feet's midpoint
    minus its impedance target's (x_ref + F/Kp) offset from the reference feet's midpoint.

    The body targets are anchored at the robot's pelvis, so the other tracking terms hardly see
    the whole body moving over its feet with a pull. This term does: the torso yields F/Kp
    relative to the stance, as the impedance law says, and no more."""
    m, f, b = env.components["motion"], env.components["forces"], _ids(env, FEET_BODIES)
    torso = POINT_NAMES.index("torso")
    err = support_relative_error_xy(f.point_pos_w(env)[:, torso], state.body_pos_w(env)[:, b],
                                    f.x_imp_w[:, torso], m.body_pos_target_w[:, b])
    return np.exp(-np.sum(err**2, axis=1) / sigma_m**2)


def _vector_tracking_exp(actual: np.ndarray, target: np.ndarray, sigma: float) -> np.ndarray:
    """exp(-mean over bodies of |actual - target|^2 / sigma^2). Shapes (N, B, 3) -> (N,)"""
    return np.exp(-np.sum((actual - target) ** 2, axis=-1).mean(axis=1) / sigma**2)


def body_pos_exp(env: CeerVectorEnv, sigma_m: float = 0.3, bodies: tuple[str, ...] = TRACKED_BODIES) -> np.ndarray:
    m, b = env.components["motion"], _ids(env, bodies)
    return _vector_tracking_exp(state.body_pos_w(env)[:, b], m.body_pos_target_w[:, b], sigma_m)


def body_rot_exp(env: CeerVectorEnv, sigma_rad: float = 0.4, bodies: tuple[str, ...] = TRACKED_BODIES) -> np.ndarray:
    """exp(-mean over bodies of the squared geodesic angle to the target / sigma^2)."""
    m, b = env.components["motion"], _ids(env, bodies)
    rel = math_np.quat_mul(math_np.quat_conj(state.body_quat_w(env)[:, b]), m.body_quat_target_w[:, b])
    return _vector_tracking_exp(math_np.quat_to_rotvec(rel), 0.0, sigma_rad)


def body_lin_vel_exp(env: CeerVectorEnv, sigma: float = 1.0, bodies: tuple[str, ...] = TRACKED_BODIES) -> np.ndarray:
    m, b = env.components["motion"], _ids(env, bodies)
    return _vector_tracking_exp(state.body_lin_vel_w(env)[:, b], m.body_lin_vel_target_w[:, b], sigma)


def body_ang_vel_exp(env: CeerVectorEnv, sigma: float = 3.14, bodies: tuple[str, ...] = TRACKED_BODIES) -> np.ndarray:
    m, b = env.components["motion"], _ids(env, bodies)
    return _vector_tracking_exp(state.body_ang_vel_w(env)[:, b], m.body_ang_vel_target_w[:, b], sigma)


def root_lin_vel_xy_exp(env: CeerVectorEnv, sigma_m_s: float = 0.5) -> np.ndarray:
    """exp(-|v_xy - v_ref_xy|^2 / sigma^2): the pelvis's horizontal velocity against the reference
    pelvis's (the anchored target's: the reference's own heading-frame velocity turned to the
    robot's heading). The anchored position targets cannot ask the pelvis to travel; this does."""
    target = env.components["motion"].body_lin_vel_target_w[:, 0, :2]
    return np.exp(-np.sum((state.root_lin_vel_w(env)[:, :2] - target) ** 2, axis=1) / sigma_m_s**2)


def root_yaw_rate_exp(env: CeerVectorEnv, sigma_rad_s: float = 0.7) -> np.ndarray:
    """exp(-(w_z - w_ref_z)^2 / sigma^2): the pelvis's turning rate (world z) against the reference's."""
    target = env.components["motion"].body_ang_vel_target_w[:, 0, 2]
    return np.exp(-(state.body_ang_vel_w(env)[:, 0, 2] - target) ** 2 / sigma_rad_s**2)


def root_pos_exp(env: CeerVectorEnv, sigma_m: float = 0.5) -> np.ndarray:
    """exp(-|root target - pelvis|_xy^2 / sigma^2): the pelvis goes where the clip goes."""
    return np.exp(-np.sum(root_target_h(env)[:, 0:2] ** 2, axis=1) / sigma_m**2)


def root_yaw_exp(env: CeerVectorEnv, sigma_rad: float = 0.5) -> np.ndarray:
    """exp(-(root target's heading - pelvis's)^2 / sigma^2): the pelvis turns as the clip does."""
    return np.exp(-root_target_h(env)[:, 2] ** 2 / sigma_rad**2)


def anchor_pos_exp(env: CeerVectorEnv, sigma_m: float = 0.3) -> np.ndarray:
    return np.exp(-np.sum(anchor_pos_error_h(env) ** 2, axis=1) / sigma_m**2)


def anchor_rot_exp(env: CeerVectorEnv, sigma_rad: float = 0.4) -> np.ndarray:
    return np.exp(-np.sum(anchor_rot_error(env) ** 2, axis=1) / sigma_rad**2)


def joint_pos_exp(env: CeerVectorEnv, sigma_rad: float = 0.5) -> np.ndarray:
    err = state.joint_pos(env) - env.components["motion"].frame.joint_pos
    return np.exp(-np.sum(err**2, axis=1) / sigma_rad**2)


def foot_contact_force_z(env: CeerVectorEnv) -> np.ndarray:
    """Vertical contact force on each foot (N), from cfrc_ext. Shape: (N, 2)"""
    b = _ids(env, FEET_BODIES) + 1
    return env.sim.cfrc_ext[:, b, 5]


def foot_slip_l2(env: CeerVectorEnv, contact_n: float = 5.0) -> np.ndarray:
    """Squared horizontal speed of feet in contact (m^2/s^2), summed over feet."""
    b = _ids(env, FEET_BODIES)
    v = state.body_lin_vel_w(env)[:, b, 0:2]
    contact = foot_contact_force_z(env) > contact_n
    return np.sum(np.sum(v**2, axis=-1) * contact, axis=1)


def foot_contact_match(env: CeerVectorEnv, contact_n: float = 5.0, ref_height_m: float = 0.1) -> np.ndarray:
    """Fraction of feet whose contact (force) matches the reference's (foot body below ref_height_m)."""
    m, b = env.components["motion"], _ids(env, FEET_BODIES)
    ref_contact = m.body_pos_target_w[:, b, 2] < ref_height_m
    contact = foot_contact_force_z(env) > contact_n
    return np.mean(ref_contact == contact, axis=1)


UNDESIRED_CONTACT_BODIES = (
    "pelvis", "left_hip_pitch_link", "left_hip_roll_link", "left_hip_yaw_link", "left_knee_link",
    "right_hip_pitch_link", "right_hip_roll_link", "right_hip_yaw_link", "right_knee_link",
    "torso_link", "left_shoulder_yaw_link", "left_elbow_link", "right_shoulder_yaw_link", "right_elbow_link",
)


def undesired_contacts(env: CeerVectorEnv, threshold_n: float = 1.0,
                       bodies: tuple[str, ...] = UNDESIRED_CONTACT_BODIES) -> np.ndarray:
    """Number of ``bodies`` whose external (contact) force exceeds ``threshold_n``."""
    f = np.linalg.norm(env.sim.cfrc_ext[:, _ids(env, bodies) + 1, 3:6], axis=-1)
    return np.sum(f > threshold_n, axis=1).astype(float)


# -------------------------------------------------------------------------- metrics
def ee_error_m(env: CeerVectorEnv) -> np.ndarray:
    """Mean distance of the hands to their impedance targets (m)."""
    f = env.components["forces"]
    return np.linalg.norm(f.point_pos_w(env)[:, :2] - f.x_imp_w[:, :2], axis=-1).mean(axis=1)


def anchor_error_m(env: CeerVectorEnv) -> np.ndarray:
    return np.linalg.norm(anchor_pos_error_h(env), axis=1)


def joint_error_rad(env: CeerVectorEnv) -> np.ndarray:
    """RMS over joints of the joint position error to the reference (rad)."""
    err = state.joint_pos(env) - env.components["motion"].frame.joint_pos
    return np.sqrt(np.mean(err**2, axis=1))


def external_force_n(env: CeerVectorEnv) -> np.ndarray:
    """Summed magnitude of the external forces at the three points (N)."""
    return np.linalg.norm(env.components["forces"].force_w, axis=-1).sum(axis=1)


# --------------------------------------------------------------------- terminations
def pelvis_height_deviates(pelvis_z_m: np.ndarray, ref_pelvis_z_m: np.ndarray, max_m: float) -> np.ndarray:
    """|pelvis height - the reference's| exceeds ``max_m``: one of the two falls. Shapes (N,) -> (N,)"""
    return np.abs(pelvis_z_m - ref_pelvis_z_m) > max_m


def pelvis_tilt_deviates(pelvis_quat_w: np.ndarray, ref_pelvis_quat_w: np.ndarray, max_gz: float) -> np.ndarray:
    """|g_z(pelvis) - g_z(reference pelvis)| of the pelvis-frame gravity exceeds ``max_gz``: the
    other fall. Shapes (N, 4) -> (N,)"""
    g_robot = math_np.projected_gravity(pelvis_quat_w)[:, 2]
    g_ref = math_np.projected_gravity(ref_pelvis_quat_w)[:, 2]
    return np.abs(g_robot - g_ref) > max_gz


def anchor_height_deviation(env: CeerVectorEnv, max_m: float = 0.25) -> np.ndarray:
    return pelvis_height_deviates(state.root_pos_w(env)[:, 2], env.components["motion"].body_pos_target_w[:, 0, 2],
                                  max_m)


def anchor_orientation_deviation(env: CeerVectorEnv, max_gz: float = 0.8) -> np.ndarray:
    """|g_z(robot) - g_z(reference)| of the pelvis-frame gravity exceeds max_gz."""
    return pelvis_tilt_deviates(state.root_quat_w(env), env.components["motion"].body_quat_target_w[:, 0], max_gz)


def foot_height_deviation(env: CeerVectorEnv, max_m: float = 0.25) -> np.ndarray:
    m, b = env.components["motion"], _ids(env, FEET_BODIES)
    return np.any(np.abs(state.body_pos_w(env)[:, b, 2] - m.body_pos_target_w[:, b, 2]) > max_m, axis=1)


def root_lag(env: CeerVectorEnv, max_m: float = 0.5, max_rad: float = 0.6) -> np.ndarray:
    """The pelvis lags the root target by more than ``max_m`` horizontally or ``max_rad`` in
    heading: it did not travel or turn with the clip."""
    target = root_target_h(env)
    return (np.linalg.norm(target[:, 0:2], axis=1) > max_m) | (np.abs(target[:, 2]) > max_rad)


def ee_deviation(env: CeerVectorEnv, max_m: float = 0.4) -> np.ndarray:
    """A hand is farther than max_m from its impedance target."""
    f = env.components["forces"]
    return np.any(np.linalg.norm(f.point_pos_w(env)[:, :2] - f.x_imp_w[:, :2], axis=-1) > max_m, axis=1)


def motion_ended(env: CeerVectorEnv) -> np.ndarray:
    return env.components["motion"].ended()


# ---------------------------------------------------------------------------- reset
def reset_from_motion(env: CeerVectorEnv, ids: np.ndarray, joint_pos_noise_rad: float = 0.05,
                      root_pos_noise_m: float = 0.02, root_yaw_noise_rad: float = 0.1,
                      vel_noise: float = 0.1) -> None:
    """Reference-state initialisation: sample (clip, time), start there with noise."""
    m = env.components["motion"]
    m.sample(env, ids)
    qpos, qvel = m.reference_state(ids)
    n, rng = len(ids), env.rng
    qpos[:, 0:2] += rng.uniform(-root_pos_noise_m, root_pos_noise_m, (n, 2))
    qpos[:, 2] += rng.uniform(0.0, root_pos_noise_m, n)  # never below the reference: no penetration
    qpos[:, 3:7] = math_np.quat_mul(math_np.quat_from_yaw(rng.uniform(-root_yaw_noise_rad, root_yaw_noise_rad, n)),
                                    qpos[:, 3:7])
    qpos[:, 7:] = np.clip(qpos[:, 7:] + rng.uniform(-joint_pos_noise_rad, joint_pos_noise_rad, (n, 29)),
                          env.joint_range[:, 0], env.joint_range[:, 1])
    qvel += rng.uniform(-vel_noise, vel_noise, qvel.shape)
    env.sim.set_state(ids, qpos, qvel, qpos[:, 7:])
