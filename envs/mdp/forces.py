"""Spring-like external forces at the hands and the torso, and the impedance targets.

Each push point (the two EE sites and a torso site) has, per episode, a mode
(none / left / right / both / partial), a stiffness k and a force cap. While a
point is active, a virtual anchor starts at the point and drifts away at a constant
velocity; the force on the body is

    F = ramp * clip_norm(k * (anchor - point), cap)                         [N]

with a ramp that rises and falls smoothly (cosine, ``ramp_s``) at the start and the
end of each on-phase. The compliant target of every point is the impedance law of
the paper (eq. 3), with fixed task-space stiffness Kp:

    x_imp = x_ref + F / Kp,      xdot_imp = xdot_ref + Fdot / Kp
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np
from ceer_envs.env_cfg import Component
from ceer_robots.g1 import EE_SITES

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv

POINT_SITES = (EE_SITES["left"], EE_SITES["right"], "imu_in_torso")
POINT_NAMES = ("left_hand", "right_hand", "torso")
MODES = ("none", "left", "right", "both", "partial")


@dataclass
class ForceCfg:
    """The springs' settings (the teacher's training values); ranges [low, high] are drawn
    uniformly per episode and point."""

    enabled: bool = True
    """False: no spring forces (the impedance targets are then the references)."""
    mode_probs: tuple[float, float, float, float, float] = (0.05, 0.15, 0.15, 0.15, 0.5)
    """Probability of each of MODES per episode; partial: each point (torso included) with p=0.5."""
    threshold_n: tuple[float, float] = (5.0, 15.0)
    """Stiffness k = threshold / threshold_dist_m, threshold drawn per episode and point."""
    threshold_dist_m: float = 0.05
    cap_n: tuple[float, float] = (20.0, 30.0)
    drift_speed_m_s: tuple[float, float] = (0.02, 0.15)
    on_s: tuple[float, float] = (1.0, 4.0)
    off_s: tuple[float, float] = (0.5, 3.0)
    ramp_s: float = 0.5
    impedance_kp_n_m: tuple[float, float, float] = (200.0, 200.0, 400.0)
    """Task-space stiffness Kp of (left hand, right hand, torso) in the impedance law."""

    def __post_init__(self) -> None:
        where = "task.forces"
        self.mode_probs = tuple(float(v) for v in self.mode_probs)
        p = np.asarray(self.mode_probs, dtype=float)
        if p.shape != (len(MODES),) or (p < 0).any() or not np.isclose(p.sum(), 1.0):
            raise ValueError(f"{where}.mode_probs: {list(self.mode_probs)}; expected {len(MODES)} non-negative "
                             f"probabilities of {'/'.join(MODES)} that sum to 1")
        for name in RANGE_FIELDS:
            value = tuple(float(v) for v in getattr(self, name))
            if len(value) != 2 or not 0.0 <= value[0] <= value[1]:
                raise ValueError(f"{where}.{name}: {list(value)}; expected a range [low, high] with 0 <= low <= high")
            setattr(self, name, value)
        for name in ("threshold_dist_m", "ramp_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{where}.{name}: {getattr(self, name)}; expected a positive number")
        self.impedance_kp_n_m = tuple(float(v) for v in self.impedance_kp_n_m)
        if len(self.impedance_kp_n_m) != len(POINT_NAMES) or min(self.impedance_kp_n_m) <= 0:
            raise ValueError(f"{where}.impedance_kp_n_m: {list(self.impedance_kp_n_m)}; expected "
                             f"{len(POINT_NAMES)} positive numbers")


RANGE_FIELDS = ("threshold_n", "cap_n", "drift_speed_m_s", "on_s", "off_s")
"""ForceCfg fields that are ranges [low, high] drawn from uniformly."""


def clip_norm(v: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """Scale rows of v (..., 3) down to a norm of at most cap (...)."""
    norm = np.linalg.norm(v, axis=-1)
    scale = np.minimum(1.0, cap / np.maximum(norm, 1e-12))
    return v * scale[..., None]


def spring_force(anchor: np.ndarray, point: np.ndarray, k: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """F = clip_norm(k (anchor - point), cap). Shapes (..., 3), (..., 3), (...), (...)."""
    return clip_norm(k[..., None] * (anchor - point), cap)


def impedance_target(x_ref: np.ndarray, force: np.ndarray, kp: np.ndarray) -> np.ndarray:
    """x_imp = x_ref + Kp^-1 f_ext (isotropic Kp per point). Shapes (..., 3), (..., 3), (...)."""
    return x_ref + force / kp[..., None]


def smooth_ramp(t_on: np.ndarray, t_left: np.ndarray, ramp_s: float) -> np.ndarray:
    """0 -> 1 over ``ramp_s`` after switching on, 1 -> 0 over the last ``ramp_s`` (cosine)."""
    up = np.clip(t_on / ramp_s, 0.0, 1.0)
    down = np.clip(t_left / ramp_s, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * np.minimum(up, down))


class SpringField:
    """The springs' schedule and forces of N worlds' push points, from the points' world positions
    alone (no simulation): each episode's mode, stiffness and cap, the on/off phases, the drifting
    anchors and the ramped, capped forces. Arrays (N, P points, ...). ``SpringForces`` applies it
    to the vector env; a deployment loop (``ceer_rl.deploy``) to its own simulation."""

    def __init__(self, cfg: ForceCfg | None, num_worlds: int, num_points: int = len(POINT_NAMES)) -> None:
        self.cfg = cfg or ForceCfg()
        self.enabled = self.cfg.enabled
        n, p = num_worlds, num_points
        self.active = np.zeros((n, p), dtype=bool)
        """The point takes part in this episode's mode."""
        self.on = np.zeros((n, p), dtype=bool)
        self.phase_t = np.zeros((n, p))
        """Time since the phase started (s)."""
        self.phase_len = np.zeros((n, p))
        self.k = np.zeros((n, p))
        self.cap = np.zeros((n, p))
        self.anchor_w = np.zeros((n, p, 3))
        self.drift_w = np.zeros((n, p, 3))
        self.force_w = np.zeros((n, p, 3))
        """Force applied at each point (world frame, N)."""
        self.spring_w = np.zeros((n, p, 3))
        """Unramped, uncapped spring force k (anchor - point) (world frame, N)."""
        self._prev_force_w = np.zeros((n, p, 3))

    def start_episodes(self, ids: np.ndarray, rng: np.random.Generator, point_pos_w: np.ndarray) -> None:
        """Draw a new episode's springs for worlds ``ids``; ``point_pos_w``: every world's points (N, P, 3)."""
        n, c = len(ids), self.cfg
        mode = rng.choice(len(MODES), size=n, p=c.mode_probs)
        act = np.zeros((n, 3), dtype=bool)
        act[:, 0] = np.isin(mode, (1, 3))
        act[:, 1] = np.isin(mode, (2, 3))
        partial = mode == 4
        pick = rng.random((n, 3)) < 0.5
        pick[~pick.any(axis=1), 2] = True  # at least one point
        act[partial] = pick[partial]
        self.active[ids] = act if self.enabled else False
        self.k[ids] = rng.uniform(*c.threshold_n, (n, 3)) / c.threshold_dist_m
        self.cap[ids] = rng.uniform(*c.cap_n, (n, 3))
        self.on[ids] = False
        self.phase_t[ids] = 0.0
        self.phase_len[ids] = rng.uniform(*c.off_s, (n, 3))
        self.force_w[ids] = 0.0
        self.spring_w[ids] = 0.0
        self._prev_force_w[ids] = 0.0
        self.anchor_w[ids] = point_pos_w[ids]

    def advance(self, rng: np.random.Generator, point_pos_w: np.ndarray, dt: float) -> np.ndarray:
        """Advance the on/off schedule and the anchors by ``dt`` (s) and return the forces at the
        points ``point_pos_w`` (N, P, 3) (also in ``force_w``)."""
        c = self.cfg
        self.phase_t += dt
        switch = self.phase_t >= self.phase_len
        if switch.any():
            w, p = np.nonzero(switch)
            turning_on = ~self.on[w, p]
            self.on[w, p] = turning_on
            self.phase_t[w, p] = 0.0
            lo = np.where(turning_on, c.on_s[0], c.off_s[0])
            hi = np.where(turning_on, c.on_s[1], c.off_s[1])
            self.phase_len[w, p] = rng.uniform(lo, hi)
            # a new on-phase: the anchor starts at the point and drifts in a random direction
            on_w, on_p = w[turning_on], p[turning_on]
            self.anchor_w[on_w, on_p] = point_pos_w[on_w, on_p]
            direction = math_np.normalize(rng.normal(size=(len(on_w), 3)))
            self.drift_w[on_w, on_p] = direction * rng.uniform(*c.drift_speed_m_s, (len(on_w), 1))
        live = self.active & self.on
        self.anchor_w += np.where(live[..., None], self.drift_w * dt, 0.0)
        self.spring_w = self.k[..., None] * (self.anchor_w - point_pos_w) * live[..., None]
        ramp = smooth_ramp(self.phase_t, self.phase_len - self.phase_t, c.ramp_s) * live
        self._prev_force_w[:] = self.force_w
        self.force_w = spring_force(self.anchor_w, point_pos_w, self.k, self.cap) * ramp[..., None]
        return self.force_w

    def impedance(self, x_ref_w: np.ndarray, v_ref_w: np.ndarray, kp: np.ndarray, dt: float
                  ) -> tuple[np.ndarray, np.ndarray]:
        """The points' impedance targets (x_imp, xdot_imp), world frame, of references (N, P, 3)
        under the current forces: eq. 3 with stiffness ``kp`` (P,); ``dt``: the forces' update step (s)."""
        x_imp = impedance_target(x_ref_w, self.force_w, kp)
        return x_imp, v_ref_w + (self.force_w - self._prev_force_w) / (kp[:, None] * dt)


def site_reference_w(body_pos_w: np.ndarray, body_quat_w: np.ndarray, body_lin_vel_w: np.ndarray,
                     body_ang_vel_w: np.ndarray, site_local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World position and velocity of sites fixed at ``site_local`` (P, 3) in bodies with the
    given poses and velocities ((N, P, 3), (N, P, 4), (N, P, 3), (N, P, 3))."""
    offset = math_np.quat_rotate(body_quat_w, np.broadcast_to(site_local, body_quat_w.shape[:-1] + (3,)))
    return body_pos_w + offset, body_lin_vel_w + math_np.cross(body_ang_vel_w, offset)


class SpringForces(SpringField, Component):
    """External spring forces and impedance targets of every world. Arrays (N, 3 points, ...)."""

    def __init__(self, env: CeerVectorEnv, cfg: ForceCfg | None = None) -> None:
        super().__init__(cfg, env.num_envs, len(POINT_SITES))
        m = env.model
        self.site_ids = np.array([m.site(s).id for s in POINT_SITES])
        self.body_ids = m.site_bodyid[self.site_ids]
        self.site_local = m.site_pos[self.site_ids].copy()
        self.kp = np.array(self.cfg.impedance_kp_n_m)
        n, p = env.num_envs, len(POINT_SITES)
        self.x_ref_w = np.zeros((n, p, 3))
        self.v_ref_w = np.zeros((n, p, 3))
        self.x_imp_w = np.zeros((n, p, 3))
        self.v_imp_w = np.zeros((n, p, 3))
        self.probe_force_w: np.ndarray | None = None
        """(N, 3 points, 3) world-frame forces (N) applied instead of the springs while set: a
        probe of the policy with a known push (``ceer-eval pull``); None: the springs."""

    def point_pos_w(self, env: CeerVectorEnv) -> np.ndarray:
        return env.sim.site_xpos[:, self.site_ids]

    def reset(self, env: CeerVectorEnv, ids: np.ndarray) -> None:
        self.start_episodes(ids, env.rng, self.point_pos_w(env))
        self._update_impedance(env)

    def pre_physics(self, env: CeerVectorEnv) -> None:
        """Advance the on/off schedule and the anchors; apply the forces as xfrc_applied."""
        point = self.point_pos_w(env)
        self.advance(env.rng, point, env.step_dt)
        if self.probe_force_w is not None:
            self.force_w = np.array(self.probe_force_w, dtype=float).reshape(self.force_w.shape)
        self._apply(env, point)

    def _apply(self, env: CeerVectorEnv, point: np.ndarray) -> None:
        xfrc = env.sim.xfrc_applied
        xfrc[:, self.body_ids] = 0.0
        wrench = point_wrenches(point, env.sim.xipos[:, self.body_ids], self.force_w)
        for k, b in enumerate(self.body_ids):  # bodies may repeat: accumulate
            xfrc[:, b] += wrench[:, k]

    def post_physics(self, env: CeerVectorEnv) -> None:
        self._update_impedance(env)

    def _update_impedance(self, env: CeerVectorEnv) -> None:
        motion = env.components.get("motion")
        if motion is None:  # no reference: the targets are the points themselves
            self.x_ref_w = self.point_pos_w(env).copy()
            self.v_ref_w[:] = 0.0
        else:
            b = self.body_ids - 1  # motion arrays exclude the world body
            self.x_ref_w, self.v_ref_w = site_reference_w(
                motion.body_pos_target_w[:, b], motion.body_quat_target_w[:, b], motion.body_lin_vel_target_w[:, b],
                motion.body_ang_vel_target_w[:, b], self.site_local)
        self.x_imp_w, self.v_imp_w = self.impedance(self.x_ref_w, self.v_ref_w, self.kp, env.step_dt)


def point_wrenches(point_w: np.ndarray, com_w: np.ndarray, force_w: np.ndarray) -> np.ndarray:
    """The wrench (force, torque about the body's centre of mass ``com_w``; N, N m) of each force
    (..., 3) at its point (..., 3): rows (..., 6) in ``xfrc_applied``'s layout."""
    return np.concatenate((force_w, math_np.cross(point_w - com_w, force_w)), axis=-1)


def make_spring_forces(cfg: ForceCfg | None = None):
    return lambda env: SpringForces(env, cfg)
