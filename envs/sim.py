"""N worlds of one MjModel, stepped on native threads by ``mujoco.batch.Batch``.

All state lives in batched numpy arrays that ``mujoco.batch`` keeps in sync with
the C side: writes to ``qpos``, ``qvel``, ``ctrl``, ``xfrc_applied`` are the state of
the next step; derived fields (``xpos``, ``site_xpos``, ``cfrc_ext`` ...) are refreshed
after every call. :meth:`step` runs ``decimation`` physics substeps and then makes the
position- and velocity-dependent fields current at the new state (``mjSTAGE_VEL``),
so observations describe the state the policy acts on. Acceleration-dependent fields
(``actuator_force``, ``cfrc_ext``) describe the last substep.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import batch as mj_batch

# mjtWarning indices that mean the simulation went unstable; MuJoCo resets such a
# world to qpos0 inside mj_step and raises the warning counter.
_UNSTABLE_WARNINGS = np.array([
    mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC,
], dtype=int)


class BatchedSim:
    """Batched MuJoCo simulation of ``num_worlds`` copies of ``model``.

    Attributes are live ``(num_worlds, ...)`` arrays; see :meth:`mujoco.batch.Batch.bind`.
    """

    def __init__(self, model: mujoco.MjModel, num_worlds: int, decimation: int, nthread: int = 0) -> None:
        if num_worlds < 1:
            raise ValueError(f"num_worlds must be >= 1, got {num_worlds}")
        if decimation < 1:
            raise ValueError(f"decimation must be >= 1, got {decimation}")
        self.model = model
        self.num_worlds = num_worlds
        self.decimation = decimation
        self.batch = mj_batch.Batch(model, num_worlds, nthread=nthread, persistent=True)
        b = self.batch
        # state (writable views of the state rows)
        self.time = b.bind("time")
        self.qpos = b.bind("qpos")
        self.qvel = b.bind("qvel")
        self.ctrl = b.bind("ctrl")
        self.xfrc_applied = b.bind("xfrc_applied")
        # derived (read-only, refreshed by every call)
        self.xpos = b.bind("xpos")
        self.xquat = b.bind("xquat")
        self.xipos = b.bind("xipos")
        self.cvel = b.bind("cvel")
        self.subtree_com = b.bind("subtree_com")
        self.site_xpos = b.bind("site_xpos")
        self.site_xmat = b.bind("site_xmat")
        self.actuator_force = b.bind("actuator_force")
        self.cfrc_ext = b.bind("cfrc_ext")
        self.sensordata = b.bind("sensordata")
        self._warn_count = np.zeros((num_worlds, len(_UNSTABLE_WARNINGS)), dtype=np.int64)

    @property
    def nthread(self) -> int:
        return self.batch.nthread

    @property
    def physics_dt(self) -> float:
        return float(self.model.opt.timestep)

    def step(self) -> np.ndarray:
        """Advance every world by ``decimation`` substeps.

        Returns:
            Boolean mask of worlds that went unstable during the call (MuJoCo reset
            them to ``qpos0``) or whose state is no longer finite. Shape: (num_worlds,)
        """
        self.batch.step(nstep=self.decimation, stage=mujoco.mjtStage.mjSTAGE_VEL)
        counts = self.batch.warning[:, _UNSTABLE_WARNINGS, 1]
        unstable = (counts != self._warn_count).any(axis=1)
        self._warn_count[:] = counts
        unstable |= ~np.isfinite(self.qpos).all(axis=1)
        unstable |= ~np.isfinite(self.qvel).all(axis=1)
        return unstable

    def refresh(self, ids: np.ndarray) -> None:
        """Recompute position/velocity stages of worlds ``ids`` after writing their qpos or qvel.

        A persistent batch continues its next step from the stages computed at the
        end of the last call, so a write to ``qpos``/``qvel`` between calls must be
        followed by this (controls and applied forces need not).
        """
        if len(ids):
            self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_VEL)

    def set_state(self, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        """Overwrite the state of worlds ``ids`` and recompute their derived fields."""
        if len(ids) == 0:
            return
        self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        self.qpos[ids] = qpos
        self.qvel[ids] = qvel
        self.ctrl[ids] = ctrl
        self.xfrc_applied[ids] = 0.0
        self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
        # mj_resetData cleared the warning counters of these worlds
        self._warn_count[ids] = self.batch.warning[ids][:, _UNSTABLE_WARNINGS, 1]
