"""Observation terms. Shape of every term: (N, d)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np
from ceer_envs.mdp import imu, state

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv


def projected_gravity(env: CeerVectorEnv) -> np.ndarray:
    """Gravity direction in the pelvis frame (unit vector)."""
    return math_np.projected_gravity(state.root_quat_w(env))


def root_ang_vel_b(env: CeerVectorEnv) -> np.ndarray:
    return state.root_ang_vel_b(env)


def imu_accel_b(env: CeerVectorEnv) -> np.ndarray:
    """The pelvis accelerometer's mean specific force over the last step, pelvis frame (m/s^2;
    ``ceer_envs.mdp.imu``); needs the task's ``accelerometer`` component."""
    return env.components[imu.ACCELEROMETER].specific_force_b(env)


def root_lin_vel_b(env: CeerVectorEnv) -> np.ndarray:
    return state.root_lin_vel_b(env)


def root_height(env: CeerVectorEnv) -> np.ndarray:
    return state.root_pos_w(env)[:, 2:3]


def joint_pos_rel(env: CeerVectorEnv) -> np.ndarray:
    """Joint positions relative to the default pose (rad)."""
    return state.joint_pos(env) - env.default_joint_pos


def joint_vel(env: CeerVectorEnv) -> np.ndarray:
    return state.joint_vel(env)


def last_action(env: CeerVectorEnv) -> np.ndarray:
    """The action applied at the last policy step (policy units)."""
    return env.action


def actuator_torque(env: CeerVectorEnv) -> np.ndarray:
    """Actuator torques during the last physics substep (N m)."""
    return env.sim.actuator_force


def actuator_target(env: CeerVectorEnv) -> np.ndarray:
    """Joint position targets sent to the actuators (rad), relative to the default pose."""
    return env.sim.ctrl - env.default_joint_pos


def push_velocity_h(env: CeerVectorEnv) -> np.ndarray:
    """The last velocity kick given to the pelvis (heading frame, m/s), decaying each step."""
    return state.to_heading(env, env.push_vel_w)
