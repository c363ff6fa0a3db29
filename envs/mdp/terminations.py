"""Termination terms: boolean masks. Shape: (N,)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np
from ceer_envs.mdp import state

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv


def time_out(env: CeerVectorEnv) -> np.ndarray:
    return env.episode_length >= env.max_episode_length


def root_height_below(env: CeerVectorEnv, min_height_m: float) -> np.ndarray:
    return state.root_pos_w(env)[:, 2] < min_height_m


def bad_orientation(env: CeerVectorEnv, max_tilt_rad: float) -> np.ndarray:
    """The pelvis z axis is tilted from vertical by more than ``max_tilt_rad``."""
    g = math_np.projected_gravity(state.root_quat_w(env))
    return g[:, 2] > -np.cos(max_tilt_rad)


def unstable(env: CeerVectorEnv) -> np.ndarray:
    """The physics of the world diverged at this step (NaN or a MuJoCo reset)."""
    return env.unstable
