"""The pelvis IMU's accelerometer, as the policy can read it at 50 Hz.

An accelerometer reads the specific force f = a - g (m/s^2) at its site: (0, 0, +9.81) in an
upright robot at rest, 0 in free fall. Read once a policy step, the useful quantity is its mean
over the step, which is the velocity change of the site over the step:

    f_w = (v_site(t) - v_site(t - step_dt)) / step_dt - g_w,      reading = R_pelvis^T f_w

in the pelvis frame (the axes the gyro and the projected gravity are given in). A pelvis kick,
an impulse, is in it at the step it happened; a sample of the instantaneous acceleration would
miss it. The site's velocity is the pelvis's plus the lever arm: v_site = v_pelvis + R (w_b x r_b).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np
from ceer_envs.env_cfg import Component
from ceer_envs.mdp import state
from ceer_robots.g1 import IMU_SITE

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv

ACCELEROMETER = "accelerometer"
"""The component's name in ``env.components``."""


def site_lin_vel_w(env: CeerVectorEnv, offset_b: np.ndarray) -> np.ndarray:
    """Linear velocity (world frame, m/s) of the point ``offset_b`` (pelvis frame, m) fixed to the
    pelvis. Shape: (N, 3)"""
    q = state.root_quat_w(env)
    lever_w = math_np.quat_rotate(q, math_np.cross(state.root_ang_vel_b(env), np.broadcast_to(offset_b, (len(q), 3))))
    return state.root_lin_vel_w(env) + lever_w


class Accelerometer(Component):
    """Keeps each world's IMU-site velocity at the last policy step, and the mean acceleration
    over the step since (0 right after a reset: the first reading is gravity's alone)."""

    def __init__(self, env: CeerVectorEnv) -> None:
        site = env.model.site(IMU_SITE).id
        if env.model.site_bodyid[site] != 1:
            raise ValueError(f"{IMU_SITE}: on body {env.model.body(env.model.site_bodyid[site]).name!r}; "
                             "the accelerometer expects a site on the pelvis (the free-joint body)")
        self.offset_b = env.model.site_pos[site].copy()
        """The IMU's position on the pelvis (pelvis frame, m)."""
        self.gravity_w = env.model.opt.gravity.copy()
        self.vel_w = np.zeros((env.num_envs, 3))
        """The site's velocity at the end of the last step (world frame, m/s)."""
        self.accel_w = np.zeros((env.num_envs, 3))
        """The site's mean acceleration over the last step (world frame, m/s^2)."""

    def reset(self, env: CeerVectorEnv, ids: np.ndarray) -> None:
        self.vel_w[ids] = site_lin_vel_w(env, self.offset_b)[ids]
        self.accel_w[ids] = 0.0

    def post_physics(self, env: CeerVectorEnv) -> None:
        vel = site_lin_vel_w(env, self.offset_b)
        self.accel_w[:] = (vel - self.vel_w) / env.step_dt
        self.vel_w[:] = vel

    def specific_force_b(self, env: CeerVectorEnv) -> np.ndarray:
        """The mean specific force over the last step, pelvis frame (m/s^2). Shape: (N, 3)"""
        return math_np.quat_rotate_inverse(state.root_quat_w(env), self.accel_w - self.gravity_w)
