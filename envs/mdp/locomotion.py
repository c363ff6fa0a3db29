"""Terms of the walking task: velocity tracking, the feet's stepping, posture regularisers.

The velocity terms read the ``velocity_command`` component (``ceer_envs.mdp.velocity_command``);
the stepping terms read the ``feet`` component (:class:`FeetContact`: how long each foot has been
in the air or on the ground). Frames: ``_h`` the robot's heading frame.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from ceer_envs import math_np
from ceer_envs.env_cfg import Component
from ceer_envs.mdp import state
from ceer_envs.mdp.tracking import FEET_BODIES, _ids, foot_contact_force_z
from ceer_envs.mdp.velocity_command import velocity_command_of
from ceer_robots.g1 import joint_indices

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv

FEET = "feet"
"""The :class:`FeetContact` component's name in a task's ``components``."""
CONTACT_N = 5.0
"""A foot whose vertical contact force exceeds this (N) is on the ground."""


class FeetContact(Component):
    """Per world and foot (left, right, ``FEET_BODIES``): on the ground or not, and for how long (s)
    it has been in its current state; ``stand_height_m``: the feet bodies' height standing."""

    def __init__(self, env: CeerVectorEnv) -> None:
        n = env.num_envs
        self.contact = np.ones((n, 2), dtype=bool)
        self.air_s = np.zeros((n, 2))
        self.contact_s = np.zeros((n, 2))
        data = mujoco.MjData(env.model)
        data.qpos[:] = env.stand_qpos
        mujoco.mj_kinematics(env.model, data)
        self.stand_height_m = np.array([data.body(b).xpos[2] for b in FEET_BODIES])

    def reset(self, env: CeerVectorEnv, ids: np.ndarray) -> None:
        self.contact[ids] = True
        self.air_s[ids] = 0.0
        self.contact_s[ids] = 0.0

    def post_physics(self, env: CeerVectorEnv) -> None:
        self.update(foot_contact_force_z(env) > CONTACT_N, env.step_dt)

    def update(self, contact: np.ndarray, dt: float) -> None:
        """One step of ``dt`` seconds with the feet's new contact states (N, 2)."""
        self.air_s = np.where(contact, 0.0, self.air_s + dt)
        self.contact_s = np.where(contact, self.contact_s + dt, 0.0)
        self.contact = contact.copy()


@functools.cache
def _joint_ids(names: tuple[str, ...]) -> np.ndarray:
    return np.array(joint_indices(names, "joints"))


# ----------------------------------------------------------------------- rewards
def lin_vel_track_exp(env: CeerVectorEnv, sigma_m_s: float = 0.5) -> np.ndarray:
    """exp(-|v_xy - v_cmd|^2 / sigma^2): the pelvis's horizontal velocity in the heading frame
    against the commanded one."""
    return np.exp(-np.sum(_lin_vel_error_h(env) ** 2, axis=1) / sigma_m_s**2)


def yaw_rate_track_exp(env: CeerVectorEnv, sigma_rad_s: float = 0.5) -> np.ndarray:
    """exp(-(w_z - w_cmd)^2 / sigma^2) of the pelvis's turning rate (world z)."""
    w = state.body_ang_vel_w(env)[:, 0, 2]
    return np.exp(-(w - velocity_command_of(env).velocity[:, 2]) ** 2 / sigma_rad_s**2)


def lin_vel_z_l2(env: CeerVectorEnv) -> np.ndarray:
    """The pelvis's vertical speed squared (m^2/s^2)."""
    return state.root_lin_vel_w(env)[:, 2] ** 2


def ang_vel_xy_l2(env: CeerVectorEnv) -> np.ndarray:
    """The pelvis's roll and pitch rates squared (rad^2/s^2, pelvis frame)."""
    return np.sum(state.root_ang_vel_b(env)[:, 0:2] ** 2, axis=1)


def flat_orientation_l2(env: CeerVectorEnv) -> np.ndarray:
    """|g_xy|^2 of the pelvis-frame gravity direction: 0 upright, sin^2(tilt) tilted."""
    return np.sum(math_np.projected_gravity(state.root_quat_w(env))[:, 0:2] ** 2, axis=1)


def commanded_height_l2(env: CeerVectorEnv) -> np.ndarray:
    """(pelvis height - the command's root_z)^2 (m^2)."""
    return (state.root_pos_w(env)[:, 2] - velocity_command_of(env).root_z_m) ** 2


def feet_air_time_biped(env: CeerVectorEnv, threshold_s: float = 0.4) -> np.ndarray:
    """While one foot is on the ground and the other in the air: the shorter of the two feet's times
    in their state (s), up to ``threshold_s``; 0 in double support, in flight, and while the
    command is to stand still. It pays long, alternating steps."""
    feet = env.components[FEET]
    single = feet.contact.sum(axis=1) == 1
    in_mode = np.where(feet.contact, feet.contact_s, feet.air_s)
    reward = np.where(single, np.minimum(in_mode.min(axis=1), threshold_s), 0.0)
    return reward * velocity_command_of(env).moving()


def feet_flight(env: CeerVectorEnv) -> np.ndarray:
    """1 while both feet are off the ground (use a negative weight: walk, do not hop)."""
    return (~env.components[FEET].contact).all(axis=1).astype(np.float64)


def still_feet_air(env: CeerVectorEnv) -> np.ndarray:
    """Feet in the air while the command is to stand still (use a negative weight)."""
    feet = env.components[FEET]
    return (~feet.contact).sum(axis=1) * ~velocity_command_of(env).moving()


def feet_swing_height_l2(env: CeerVectorEnv, height_m: float = 0.08) -> np.ndarray:
    """Squared error (m^2) of the swinging feet's clearance against ``height_m``, from below and
    from above, summed over the feet in the air; a foot's clearance is its body's height above its
    standing height. (Paid on the shortfall alone, a walker's swings grew to 0.47 m:
    docs/experiments/2026-12-24-gait-clock.md.)"""
    feet = env.components[FEET]
    z = state.body_pos_w(env)[:, _ids(env, FEET_BODIES), 2] - feet.stand_height_m
    return np.sum((z - height_m) ** 2 * ~feet.contact, axis=1)


def joint_deviation_l1(env: CeerVectorEnv, joints: tuple[str, ...]) -> np.ndarray:
    """Summed |q - q_default| (rad) of ``joints``."""
    ids = _joint_ids(joints)
    return np.sum(np.abs(state.joint_pos(env)[:, ids] - env.default_joint_pos[ids]), axis=1)


def stand_still_l1(env: CeerVectorEnv) -> np.ndarray:
    """Summed |q - q_default| (rad) of every joint while the command is to stand still."""
    err = np.sum(np.abs(state.joint_pos(env) - env.default_joint_pos), axis=1)
    return err * ~velocity_command_of(env).moving()


def _lin_vel_error_h(env: CeerVectorEnv) -> np.ndarray:
    """The pelvis's horizontal velocity minus the commanded one, heading frame (m/s). Shape: (N, 2)"""
    return state.to_heading(env, state.root_lin_vel_w(env))[:, 0:2] - velocity_command_of(env).velocity[:, 0:2]


# ------------------------------------------------------------------------ metrics
def lin_vel_error_m_s(env: CeerVectorEnv) -> np.ndarray:
    """|v_xy - v_cmd| (m/s, heading frame)."""
    return np.linalg.norm(_lin_vel_error_h(env), axis=1)


def yaw_rate_error_rad_s(env: CeerVectorEnv) -> np.ndarray:
    return np.abs(state.body_ang_vel_w(env)[:, 0, 2] - velocity_command_of(env).velocity[:, 2])
