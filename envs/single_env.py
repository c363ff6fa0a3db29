"""One world of a CEER task as a ``gymnasium.Env`` (what Sync/AsyncVectorEnv wrap)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class SingleWorldEnv(gym.Env):
    """Wraps a one-world :class:`CeerVectorEnv`; resets are left to the caller, as Gymnasium expects."""

    metadata = {"render_modes": []}

    def __init__(self, vec_env) -> None:
        if vec_env.num_envs != 1:
            raise ValueError(f"SingleWorldEnv needs a one-world env, got num_envs={vec_env.num_envs}")
        self.vec_env = vec_env
        vec_env.return_final_obs = False
        self.observation_space = vec_env.single_observation_space
        self.action_space = vec_env.single_action_space

    @property
    def model(self):
        return self.vec_env.model

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        obs, _ = self.vec_env.reset(seed=seed)
        return {g: v[0] for g, v in obs.items()}, {}

    def step(self, action):
        obs, rew, term, trunc, info = self.vec_env.step(np.asarray(action, dtype=np.float32)[None])
        # the inner env already started a new episode; report the step as Gymnasium does
        return ({g: v[0] for g, v in obs.items()}, float(rew[0]), bool(term[0]), bool(trunc[0]),
                {"reward_terms": {k: float(v[0]) for k, v in info["reward_terms"].items()}})
