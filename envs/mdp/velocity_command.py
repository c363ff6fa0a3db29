"""Sampled walking commands: a heading-frame velocity and turning rate per world, as an EE-root command.

Each world holds a velocity (vx, vy in m/s, heading frame) and a turning rate (rad/s), drawn at
every reset and again every U(``resample_s``) seconds; a share of the draws stands still. The
``command_ee`` it gives the policy (:func:`command_ee`) is the 16-D EE-root command of
``ceer_envs.command``: the root part is the arc the velocity traces over the command's horizon
(``root_motion_from_velocity``), the root height is drawn with it (the walker holds it) and the
hands are the standing pose's moved by a random offset, drawn with it too. Nothing pays the hands:
they vary so that a walker learns to ignore them, as it must when a student's command file or a
teleoperator moves them (an input that never varied in training is out of range for its
observation normaliser the first time it does).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from ceer_envs import math_np
from ceer_envs.command import ee_root_command, root_motion_from_velocity
from ceer_envs.env_cfg import Component
from ceer_robots.g1 import EE_SITES

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv

VELOCITY_COMMAND = "velocity_command"
"""The component's name in a task's ``components``."""
HAND_COLUMNS = np.arange(4, 16)
"""The hands' columns of the EE-root command (``ceer_envs.command.COLUMNS``)."""


@dataclass
class VelocityCommandCfg:
    """Ranges the walking commands are drawn from (uniformly, each axis on its own). The defaults
    reach the held-out locomotion clips' commands (a backward jog at up to 1.6 m/s, a turn in place
    at up to 1.05 rad/s); ``stage=walker`` starts narrower (its schedule)."""

    lin_vel_x_m_s: tuple[float, float] = (-1.6, 1.2)
    lin_vel_y_m_s: tuple[float, float] = (-0.4, 0.4)
    yaw_rate_rad_s: tuple[float, float] = (-1.2, 1.2)
    standing_share: float = 0.15
    """Share of the draws that stand still (all three zero)."""
    min_speed: float = 0.1
    """A draw whose speed (m/s) and turning rate (rad/s) are both below this stands still instead."""
    resample_s: tuple[float, float] = (4.0, 8.0)
    """A new command every U(low, high) seconds."""
    ramp_m_s2: float = 0.0
    """How fast the command's velocity moves to a new draw (m/s^2, vx and vy each; 0: at once). With
    a ramp every episode starts from a still command, as a joystick's rate-limited command would."""
    ramp_rad_s2: float = 0.0
    """The same for the turning rate (rad/s^2; 0: at once)."""
    root_z_m: tuple[float, float] = (0.72, 0.79)
    """The commanded pelvis height (m; standing: 0.757)."""
    hand_offset_m: float = 0.3
    """Each hand's commanded position: the standing one plus U(+-this) per axis (m, heading frame)."""
    hand_rotation_rad: float = 0.6
    """Each hand's commanded orientation: the standing one's rotation vector plus U(+-this) per axis."""

    def __post_init__(self) -> None:
        for name in ("lin_vel_x_m_s", "lin_vel_y_m_s", "yaw_rate_rad_s", "resample_s", "root_z_m"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not lo <= hi:
                raise ValueError(f"task.command.{name}: {[lo, hi]}; expected a range [low, high] with low <= high")
            setattr(self, name, (lo, hi))
        if self.resample_s[0] <= 0:
            raise ValueError(f"task.command.resample_s: {list(self.resample_s)}; expected positive seconds")
        if not 0.0 <= self.standing_share <= 1.0:
            raise ValueError(f"task.command.standing_share: {self.standing_share}; expected a share in [0, 1]")
        for name in ("min_speed", "hand_offset_m", "hand_rotation_rad", "ramp_m_s2", "ramp_rad_s2"):
            if getattr(self, name) < 0:
                raise ValueError(f"task.command.{name}: {getattr(self, name)}; expected >= 0")
        if self.root_z_m[0] <= 0:
            raise ValueError(f"task.command.root_z_m: {list(self.root_z_m)}; expected positive heights (m)")


class VelocityCommand(Component):
    """The walking command of every world (``velocity``: (N, 3) = vx, vy in the heading frame, m/s,
    and the turning rate, rad/s; ``root_z_m`` (N,) the pelvis height; ``hands`` (N, 12) the hands'
    columns of the command) and the standing EE-root command the hands are drawn around.
    ``target`` (N, 3) is the last draw, which ``velocity`` follows at the config's ramp (or takes at
    once)."""

    def __init__(self, env: CeerVectorEnv, cfg: VelocityCommandCfg) -> None:
        self.cfg = cfg
        n = env.num_envs
        self.standing_command = standing_command(env.model, env.stand_qpos)
        self.velocity = np.zeros((n, 3))
        self.target = np.zeros((n, 3))
        self.ramps = np.array([cfg.ramp_m_s2, cfg.ramp_m_s2, cfg.ramp_rad_s2])
        self.instant_axes = np.flatnonzero(self.ramps == 0.0)  # the axes that take each draw at once
        self.ramped_axes = np.flatnonzero(self.ramps > 0.0)
        self.root_z_m = np.full(n, self.standing_command[2])
        self.hands = np.tile(self.standing_command[HAND_COLUMNS], (n, 1))
        self.timer_s = np.zeros(n)

    def reset(self, env: CeerVectorEnv, ids: np.ndarray) -> None:
        self.velocity[ids] = 0.0
        self._draw(env, ids)

    def pre_physics(self, env: CeerVectorEnv) -> None:
        self.timer_s -= env.step_dt
        due = np.flatnonzero(self.timer_s <= 0.0)
        if len(due):
            self._draw(env, due)
        ramped = self.ramped_axes
        if len(ramped):
            step = self.ramps[ramped] * env.step_dt
            self.velocity[:, ramped] += np.clip(self.target[:, ramped] - self.velocity[:, ramped], -step, step)

    def hold(self, velocity: np.ndarray) -> None:
        """Every world's draw set to ``velocity`` (N, 3): the command moves to it at the config's ramp
        (at once without one) and stays there until the next draw."""
        self.target[:] = velocity
        self.velocity[:, self.instant_axes] = self.target[:, self.instant_axes]

    def _draw(self, env: CeerVectorEnv, ids: np.ndarray) -> None:
        n, cfg = len(ids), self.cfg
        self.target[ids] = draw_velocities(env.rng, n, cfg)
        at_once = np.ix_(ids, self.instant_axes)
        self.velocity[at_once] = self.target[at_once]
        self.root_z_m[ids] = env.rng.uniform(*cfg.root_z_m, n)
        offsets = np.tile(np.r_[np.full(3, cfg.hand_offset_m), np.full(3, cfg.hand_rotation_rad)], 2)
        self.hands[ids] = self.standing_command[HAND_COLUMNS] + env.rng.uniform(-1.0, 1.0, (n, 12)) * offsets
        self.timer_s[ids] = env.rng.uniform(*cfg.resample_s, n)

    def moving(self) -> np.ndarray:
        """Worlds whose command is not to stand still. Shape: (N,)"""
        return np.any(self.velocity != 0.0, axis=1)

    def command_ee(self) -> np.ndarray:
        """The EE-root commands (N, 16) of the worlds' draws (see the module docstring)."""
        out = np.empty((len(self.velocity), 16))
        motion = root_motion_from_velocity(self.velocity[:, 0:2], self.velocity[:, 2])
        out[:, 0:2] = motion[:, 0:2]
        out[:, 2] = self.root_z_m
        out[:, 3] = motion[:, 2]
        out[:, HAND_COLUMNS] = self.hands
        return out

    def log(self, env: CeerVectorEnv) -> dict[str, float]:
        return {"Metrics/command_speed_m_s": float(np.mean(np.linalg.norm(self.velocity[:, 0:2], axis=1)))}


def draw_velocities(rng: np.random.Generator, n: int, cfg: VelocityCommandCfg) -> np.ndarray:
    """``n`` commands (vx, vy, yaw rate) drawn as :class:`VelocityCommandCfg` says. Shape: (n, 3)"""
    v = np.stack([rng.uniform(*r, n) for r in (cfg.lin_vel_x_m_s, cfg.lin_vel_y_m_s, cfg.yaw_rate_rad_s)], axis=1)
    still = rng.uniform(size=n) < cfg.standing_share
    slow = (np.linalg.norm(v[:, 0:2], axis=1) < cfg.min_speed) & (np.abs(v[:, 2]) < cfg.min_speed)
    v[still | slow] = 0.0
    return v


def standing_command(model: mujoco.MjModel, stand_qpos: np.ndarray) -> np.ndarray:
    """The EE-root command (16,) of the robot standing still in ``stand_qpos``: no root motion, the
    pelvis's height and the hands' standing poses."""
    data = mujoco.MjData(model)
    data.qpos[:] = stand_qpos
    mujoco.mj_kinematics(model, data)
    hands = [EE_SITES["left"], EE_SITES["right"]]
    hand_pos = np.stack([data.site(s).xpos for s in hands])[None]
    hand_quat = np.empty((1, 2, 4))
    for k, s in enumerate(hands):
        mujoco.mju_mat2Quat(hand_quat[0, k], data.site(s).xmat)
    root_quat = math_np.normalize(stand_qpos[None, 3:7])
    return ee_root_command(stand_qpos[None, 0:3], root_quat, np.zeros((1, 3)), hand_pos, hand_quat)[0]


def make_velocity_command(cfg: VelocityCommandCfg):
    """The component factory of a task's ``components``."""
    return lambda env: VelocityCommand(env, cfg)


# ------------------------------------------------------------------------------ terms
def velocity_command_of(env: CeerVectorEnv) -> VelocityCommand:
    return env.components[VELOCITY_COMMAND]


def command_ee(env: CeerVectorEnv) -> np.ndarray:
    """``command_ee`` of a walking task: the sampled velocity as an EE-root command. Shape: (N, 16)"""
    return velocity_command_of(env).command_ee()


def commanded_velocity(env: CeerVectorEnv) -> np.ndarray:
    """The commanded (vx, vy, yaw rate) (heading frame; m/s, rad/s): for the critic. Shape: (N, 3)"""
    return velocity_command_of(env).velocity.copy()
