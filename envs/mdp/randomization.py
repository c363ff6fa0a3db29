"""Domain randomisation, drawn per world at every reset.

Per-world model fields are expanded in the batch (``mujoco.batch.Batch.expand``):
geom friction, body masses, the torso's centre of mass, actuator PD gains and, where
``contact_timeconst_s`` is given, the contacts' softness (every geom's solref time constant,
one draw per world: how far a foot sinks and how fast a landing's impulse builds). Beside the
model: a constant joint offset per world added to the position targets (encoder
offset: the default pose the robot holds is off by a little) and an action delay of
0 or 1 policy steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ceer_envs.env_cfg import Component

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv


@dataclass
class RandomizationCfg:
    enabled: bool = True
    """False: the nominal model, no joint offsets, no action delay."""
    friction_scale: tuple[float, float] = (0.5, 1.25)
    mass_scale: tuple[float, float] = (0.9, 1.1)
    torso_com_offset_m: float = 0.03
    torso_body: str = "torso_link"
    pd_gain_scale: tuple[float, float] = (0.9, 1.1)
    joint_offset_rad: float = 0.01
    action_delay_prob: float = 0.5
    """Probability that a world applies its action one policy step late."""
    contact_timeconst_s: tuple[float, float] | None = None
    """Range of every geom's solref time constant (s; the model's is 0.02), drawn once per world;
    None keeps the model's. MuJoCo reads a time constant under two physics steps as two steps."""

    def __post_init__(self) -> None:
        t = self.contact_timeconst_s
        if t is not None and not (len(t) == 2 and 0.0 < t[0] <= t[1]):
            raise ValueError(f"randomization.contact_timeconst_s: {t}; expected (low, high) with 0 < low <= high")


class DomainRandomization(Component):
    def __init__(self, env: CeerVectorEnv, cfg: RandomizationCfg | None = None) -> None:
        self.cfg = cfg or RandomizationCfg()
        b, m = env.sim.batch, env.model
        self.friction = b.expand("geom_friction")
        self.mass = b.expand("body_mass")
        self.ipos = b.expand("body_ipos")
        self.gainprm = b.expand("actuator_gainprm")
        self.biasprm = b.expand("actuator_biasprm")
        self.nominal = {"friction": m.geom_friction.copy(), "mass": m.body_mass.copy(), "ipos": m.body_ipos.copy(),
                        "gainprm": m.actuator_gainprm.copy(), "biasprm": m.actuator_biasprm.copy()}
        self.solref = b.expand("geom_solref") if self.cfg.contact_timeconst_s is not None else None
        self.torso = m.body(self.cfg.torso_body).id
        n = env.num_envs
        self.joint_offset = np.zeros((n, env.num_actions))
        self.delayed = np.zeros(n, dtype=bool)

    def reset(self, env: CeerVectorEnv, ids: np.ndarray) -> None:
        c, rng, n, nom = self.cfg, env.rng, len(ids), self.nominal
        friction = np.repeat(nom["friction"][None], n, axis=0)
        friction[:, :, 0] *= rng.uniform(*c.friction_scale, (n, 1))  # sliding friction of every geom
        self.friction[ids] = friction
        self.mass[ids] = nom["mass"] * rng.uniform(*c.mass_scale, (n, len(nom["mass"])))
        ipos = np.repeat(nom["ipos"][None], n, axis=0)
        ipos[:, self.torso] += rng.uniform(-c.torso_com_offset_m, c.torso_com_offset_m, (n, 3))
        self.ipos[ids] = ipos
        scale = rng.uniform(*c.pd_gain_scale, (n, env.num_actions))
        self.gainprm[ids] = nom["gainprm"]
        self.gainprm[ids, :, 0] = nom["gainprm"][:, 0] * scale
        self.biasprm[ids] = nom["biasprm"]
        self.biasprm[ids, :, 1] = nom["biasprm"][:, 1] * scale
        self.biasprm[ids, :, 2] = nom["biasprm"][:, 2] * scale
        if self.solref is not None:
            self.solref[ids, :, 0] = rng.uniform(*c.contact_timeconst_s, (n, 1))
        env.sim.batch.set_const(ids)
        self.joint_offset[ids] = rng.uniform(-c.joint_offset_rad, c.joint_offset_rad, (n, env.num_actions))
        self.delayed[ids] = rng.random(n) < c.action_delay_prob

    def pre_physics(self, env: CeerVectorEnv) -> None:
        late = self.delayed
        if late.any():
            env.sim.ctrl[late] = env.joint_pos_target(env.prev_action[late])
        env.sim.ctrl[:] += self.joint_offset


def make_randomization(cfg: RandomizationCfg | None = None):
    return lambda env: DomainRandomization(env, cfg)
