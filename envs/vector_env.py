"""The batched G1 vector env: Gymnasium ``VectorEnv`` over :class:`BatchedSim`.

One step of the policy (50 Hz):
  1. actions -> joint position targets (default pose + per-joint scale * action)
  2. interval events (pushes) for the worlds whose timer ran out
  3. ``decimation`` physics substeps of every world on native threads
  4. terminations (a world whose physics went unstable is terminated and counted)
  5. rewards: sum of weighted terms, each logged
  6. auto-reset of finished worlds (``AutoresetMode.SAME_STEP``: the returned
     observation of a finished world is its first one of the next episode; its last
     one is in ``info["final_obs"]``)
  7. observations, one float32 array per group
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from ceer_envs import mirror
from ceer_envs.env_cfg import EnvCfg
from ceer_envs.sim import BatchedSim
from ceer_envs.terms import ObservationGroup, RewardManager, TerminationManager
from ceer_robots.g1 import JOINT_DRIVES, JOINT_NAMES, compile_g1, joint_indices
from ceer_robots.g1.model import STAND_KEY


class CeerVectorEnv(VectorEnv):
    """N G1 worlds in one process, stepped by ``mujoco.batch``.

    Attributes:
        model: the MjModel shared by all worlds.
        decimation: physics substeps per policy step.
        step_dt: policy step (s).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        cfg: EnvCfg,
        num_envs: int,
        nthread: int = 0,
        seed: int | None = None,
        obs_noise: bool | None = None,
        return_final_obs: bool = True,
    ) -> None:
        self.cfg = cfg if obs_noise is None else replace(cfg, obs_noise=obs_noise)
        self.num_envs = int(num_envs)
        self.obs_noise = self.cfg.obs_noise
        self.return_final_obs = return_final_obs
        self.model = compile_g1(self.cfg.robot)
        self.decimation = self.cfg.decimation
        self.sim = BatchedSim(self.model, self.num_envs, self.decimation, nthread=nthread)
        self.step_dt = self.decimation * self.sim.physics_dt
        self.max_episode_length = int(math.ceil(self.cfg.episode_length_s / self.step_dt))
        self.rng = np.random.default_rng(seed)

        names = [self.model.joint(self.model.actuator_trnid[i, 0]).name for i in range(self.model.nu)]
        if tuple(names) != JOINT_NAMES:
            raise ValueError(f"actuator order {names} differs from JOINT_NAMES")
        key = self.model.key(STAND_KEY)
        self.stand_qpos = key.qpos.copy()
        self.default_joint_pos = key.qpos[7:].copy()
        self.joint_range = self.model.jnt_range[1:].copy()
        self.num_actions = self.model.nu
        self.action_scale = np.array([
            self.cfg.action.scale_factor * JOINT_DRIVES[j].effort_limit_nm / JOINT_DRIVES[j].kp for j in JOINT_NAMES
        ])
        """rad of joint target per unit action. Shape: (num_actions,)"""
        self.held_action_ids = np.array(joint_indices(self.cfg.action.held_joints, "action.held_joints"),
                                        dtype=np.int64)
        """The actions replaced by 0 (``action.held_joints``). Shape: (num_held,)"""

        n = self.num_envs
        self.episode_length = np.zeros(n, dtype=np.int64)
        self.action = np.zeros((n, self.num_actions), dtype=np.float32)
        self.prev_action = np.zeros_like(self.action)
        self.push_vel_w = np.zeros((n, 3))
        self.terminated = np.zeros(n, dtype=bool)
        self.truncated = np.zeros(n, dtype=bool)
        self.unstable = np.zeros(n, dtype=bool)
        self.unstable_count = 0
        """Worlds reset because their physics diverged, since construction."""
        self._event_timers = {k: np.zeros(n) for k in self.cfg.events}
        self.events_fired = {k: np.zeros(n, dtype=bool) for k in self.cfg.events}
        """Per interval event: the worlds it was applied to at the last step."""

        self.components = {name: make(self) for name, make in self.cfg.components.items()}
        self.rewards = RewardManager(self.cfg.rewards, n, self.step_dt)
        self.terminations = TerminationManager(self.cfg.terminations, n)
        self._reset_worlds(np.arange(n))
        self.obs_groups = {g: ObservationGroup(g, terms, self) for g, terms in self.cfg.observations.items()}
        self._compute_obs(np.arange(n))

        self.single_observation_space = gym.spaces.Dict({
            g: gym.spaces.Box(-np.inf, np.inf, (grp.dim,), np.float32) for g, grp in self.obs_groups.items()
        })
        self.observation_space = gym.spaces.Dict({
            g: gym.spaces.Box(-np.inf, np.inf, (n, grp.dim), np.float32) for g, grp in self.obs_groups.items()
        })
        self.single_action_space = gym.spaces.Box(-np.inf, np.inf, (self.num_actions,), np.float32)
        self.action_space = gym.spaces.Box(-np.inf, np.inf, (n, self.num_actions), np.float32)

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset every world. ``seed`` re-seeds the env's generator (and the action space)."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
            self.action_space.seed(seed)
        return self._reset_all(None)

    def reset_to(self, qpos: np.ndarray, qvel: np.ndarray):
        """Reset every world into a given state in place of the task's reset: ``qpos`` (num_envs, nq)
        and ``qvel`` (num_envs, nv), the joint targets at the joints; all else as ``reset`` leaves it
        (episode counters, actions, pushes, event timers and components restarted, observation
        histories filled)."""
        n = self.num_envs
        qpos, qvel = np.asarray(qpos, np.float64), np.asarray(qvel, np.float64)
        if qpos.shape != (n, self.model.nq) or qvel.shape != (n, self.model.nv):
            raise ValueError(f"reset_to: qpos {qpos.shape} and qvel {qvel.shape}, expected ({n}, {self.model.nq}) "
                             f"and ({n}, {self.model.nv})")
        return self._reset_all((qpos, qvel))

    def _reset_all(self, state: tuple[np.ndarray, np.ndarray] | None):
        ids = np.arange(self.num_envs)
        self._reset_worlds(ids, state)
        self._compute_obs(ids)
        return self._obs_copy(), {}

    def step(self, actions):
        info = self.step_inplace(actions)
        return (self._obs_copy(), self.rewards.reward.copy(), self.terminated.copy(),
                self.truncated.copy(), info)

    def step_inplace(self, actions) -> dict[str, Any]:
        """Step and update the observation/reward/done buffers in place; return the info dict.

        The buffers are ``obs_groups[g].buffer``, ``rewards.reward``, ``terminated``,
        ``truncated``; adapters wrap them without copies.
        """
        actions = np.asarray(actions, dtype=np.float32)
        if actions.shape != (self.num_envs, self.num_actions):
            raise ValueError(f"actions: shape {actions.shape}, expected {(self.num_envs, self.num_actions)}")
        self.prev_action[:] = self.action
        np.clip(actions, -self.cfg.action.clip, self.cfg.action.clip, out=self.action)
        self.action[~np.isfinite(self.action)] = 0.0
        self.action[:, self.held_action_ids] = 0.0
        self.sim.ctrl[:] = self.joint_pos_target(self.action)
        self._run_interval_events()
        for comp in self.components.values():
            comp.pre_physics(self)

        self.unstable[:] = self.sim.step()
        self.episode_length += 1
        self.push_vel_w *= self.cfg.push_decay
        for comp in self.components.values():
            comp.post_physics(self)

        terminated, truncated = self.terminations.compute(self)
        self.terminated[:] = terminated | self.unstable
        self.truncated[:] = truncated & ~self.terminated
        reward = self.rewards.compute(self)
        reward[self.unstable] = 0.0

        done_ids = np.flatnonzero(self.terminated | self.truncated)
        info: dict[str, Any] = {}
        if self.return_final_obs and len(done_ids):
            # the finished worlds' last observations, without moving any history on: the step's own
            # observation below moves every history by one
            histories = {g: {t: h.copy() for t, h in grp.histories.items()} for g, grp in self.obs_groups.items()}
            self._compute_obs(None)
            info["final_obs"] = {g: grp.buffer.copy() for g, grp in self.obs_groups.items()}
            info["_final_obs"] = self.terminated | self.truncated
            for g, grp in self.obs_groups.items():
                for t, h in histories[g].items():
                    grp.histories[t][:] = h
        log = self.rewards.pop_episode_sums(done_ids, self.episode_length * self.step_dt)
        for name, mask in self.terminations.masks.items():
            if len(done_ids):
                log[f"Episode_Termination/{name}"] = float(np.count_nonzero(mask[done_ids]))
        n_unstable = int(np.count_nonzero(self.unstable))
        self.unstable_count += n_unstable
        log["Metrics/unstable_worlds"] = float(n_unstable)
        for name, metric in self.cfg.metrics.items():
            log[f"Metrics/{name}"] = float(np.mean(metric(self)))
        for comp in self.components.values():
            log.update(comp.log(self))
        info["log"] = log
        info["reward_terms"] = self.rewards.step_terms
        info["unstable"] = self.unstable.copy()
        info["episode_length"] = self.episode_length.copy()

        self._reset_worlds(done_ids)
        self._compute_obs(done_ids)
        return info

    def joint_pos_target(self, action: np.ndarray) -> np.ndarray:
        """Joint position targets (rad) of policy actions. Shape: (num_envs, num_actions)"""
        return self.default_joint_pos + self.action_scale * action

    def state_dict(self) -> dict[str, dict]:
        """What a training checkpoint keeps of the env: each component's ``state_dict()``."""
        return {name: st for name, comp in self.components.items() if (st := comp.state_dict())}

    def load_state_dict(self, state: dict[str, dict]) -> None:
        """Restore :meth:`state_dict`; components the state does not name keep theirs."""
        for name, st in state.items():
            if name in self.components:
                self.components[name].load_state_dict(st)

    @property
    def sim_threads(self) -> int:
        """Native threads stepping the worlds."""
        return self.sim.nthread

    def observation_layout(self) -> dict[str, list[dict[str, Any]]]:
        """Each observation group's terms in order: name, first and last index (exclusive) in the
        group's vector, values per step, steps of history (newest first) and scale."""
        return {g: [{"term": t, "start": grp.slices[t].start, "stop": grp.slices[t].stop, "width": grp.widths[t],
                     "history": term.history, "scale": term.scale} for t, term in grp.terms.items()]
                for g, grp in self.obs_groups.items()}

    def joint_columns(self, group: str, joint_ids) -> np.ndarray:
        """The columns of ``group``'s vector that read the joints ``joint_ids`` (indices of
        ``JOINT_NAMES``): in each term with a value per joint (mirrored as joints), those joints'
        values at every step of its history. Shape: (len(joint_ids) * steps,)"""
        if group not in self.obs_groups:
            raise ValueError(f"joint_columns: no observation group {group!r}; the env has {list(self.obs_groups)}")
        grp, ids = self.obs_groups[group], np.asarray(joint_ids, dtype=np.int64).reshape(-1)
        cols = [grp.slices[t].start + h * len(JOINT_NAMES) + ids
                for t, term in grp.terms.items() if term.mirror is mirror.joints for h in range(term.history)]
        return np.concatenate(cols) if cols else np.zeros(0, dtype=np.int64)

    def observations(self) -> dict[str, np.ndarray]:
        """The live observation buffers (no copy)."""
        return {g: grp.buffer for g, grp in self.obs_groups.items()}

    # ------------------------------------------------------------ internals
    def _obs_copy(self) -> dict[str, np.ndarray]:
        return {g: grp.buffer.copy() for g, grp in self.obs_groups.items()}

    def _compute_obs(self, reset_ids: np.ndarray | None) -> None:
        if not hasattr(self, "obs_groups"):
            return
        for grp in self.obs_groups.values():
            grp.compute(self, reset_ids)

    def _reset_worlds(self, ids: np.ndarray, state: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        if len(ids) == 0:
            return
        if state is None:
            self.cfg.reset.func(self, ids, **self.cfg.reset.params)
        else:
            self.sim.set_state(ids, state[0], state[1], state[0][:, 7:])
        self.episode_length[ids] = 0
        self.action[ids] = 0.0
        self.prev_action[ids] = 0.0
        self.push_vel_w[ids] = 0.0
        for name, ev in self.cfg.events.items():
            self._event_timers[name][ids] = self.rng.uniform(*ev.interval_range_s, len(ids))
        for comp in self.components.values():
            comp.reset(self, ids)

    def _run_interval_events(self) -> None:
        for name, ev in self.cfg.events.items():
            timer = self._event_timers[name]
            timer -= self.step_dt
            ids = np.flatnonzero(timer <= 0.0)
            self.events_fired[name][:] = False
            self.events_fired[name][ids] = True
            if len(ids):
                ev.func(self, ids, **ev.params)
                timer[ids] = self.rng.uniform(*ev.interval_range_s, len(ids))
