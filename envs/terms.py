"""Terms as functions: a term pairs a function ``f(env, **params) -> (num_envs, ...)``
with a weight and parameters. Managers evaluate named collections of terms.

Reward: ``r = sum_k w_k * f_k * step_dt``; each weighted term is logged under its name,
so the reward equals the sum of its logged terms. Terms of weight 0 are skipped.
Terminations: a term returns a boolean mask; ``time_out`` terms truncate, the others
terminate. Observations: a group concatenates its terms (each flattened per world)
into one float32 buffer, optionally with a per-term history of the last K values.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ceer_envs.mirror import group_mirror

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv


@dataclass(frozen=True)
class Term:
    """A function of the env with its weight and keyword parameters."""

    func: Callable[..., np.ndarray]
    weight: float = 1.0
    params: Mapping[str, Any] = field(default_factory=dict)

    def __call__(self, env: CeerVectorEnv) -> np.ndarray:
        return self.func(env, **self.params)


@dataclass(frozen=True)
class ObsTerm:
    """An observation term: ``history`` > 1 stacks the last values, newest first."""

    func: Callable[..., np.ndarray]
    params: Mapping[str, Any] = field(default_factory=dict)
    history: int = 1
    scale: float = 1.0
    noise_std: float = 0.0
    """Std of Gaussian noise added when the env is built with ``obs_noise=True``."""
    mirror: Callable[[int], tuple[np.ndarray, np.ndarray]] | None = None
    """Left-right mirror of one value of the term (``ceer_envs.mirror``: vectors, joints ...)."""


@dataclass(frozen=True)
class TerminationTerm:
    func: Callable[..., np.ndarray]
    params: Mapping[str, Any] = field(default_factory=dict)
    time_out: bool = False
    """True: a truncation (the episode was cut, not failed)."""


def with_weights(terms: Mapping[str, Term], weights: Mapping[str, float], where: str = "reward") -> dict[str, Term]:
    """Copy of ``terms`` with the weights in ``weights`` replaced; unknown names are an error."""
    unknown = sorted(set(weights) - set(terms))
    if unknown:
        raise KeyError(f"{where}: unknown term(s) {unknown}; known terms are {sorted(terms)}")
    return {name: replace(t, weight=float(weights.get(name, t.weight))) for name, t in terms.items()}


class RewardManager:
    """Weighted sum of reward terms with per-term logging and episode sums."""

    def __init__(self, terms: Mapping[str, Term], num_envs: int, step_dt: float) -> None:
        self.terms = {k: t for k, t in terms.items() if t.weight != 0.0}
        self.step_dt = step_dt
        self.step_terms = {k: np.zeros(num_envs) for k in self.terms}
        """Weighted value of each term at the last step (``w * f * dt``). Shape: (num_envs,)"""
        self.episode_sums = {k: np.zeros(num_envs) for k in self.terms}
        self.reward = np.zeros(num_envs, dtype=np.float32)

    def compute(self, env: CeerVectorEnv) -> np.ndarray:
        total = np.zeros(self.reward.shape)
        for name, term in self.terms.items():
            value = np.asarray(term(env), dtype=np.float64)
            if value.shape != total.shape:
                raise ValueError(f"reward term {name!r} returned shape {value.shape}, expected {total.shape}")
            weighted = term.weight * self.step_dt * value
            self.step_terms[name][:] = weighted
            self.episode_sums[name] += weighted
            total += weighted
        self.reward[:] = total
        return self.reward

    def pop_episode_sums(self, ids: np.ndarray, episode_time_s: np.ndarray) -> dict[str, float]:
        """Mean over ``ids`` of each term's episode sum per second; zero those sums."""
        out: dict[str, float] = {}
        if len(ids) == 0:
            return out
        for name, sums in self.episode_sums.items():
            out[f"Episode_Reward/{name}"] = float(np.mean(sums[ids] / np.maximum(episode_time_s[ids], 1e-9)))
            sums[ids] = 0.0
        return out


class TerminationManager:
    def __init__(self, terms: Mapping[str, TerminationTerm], num_envs: int) -> None:
        self.terms = dict(terms)
        self.masks = {k: np.zeros(num_envs, dtype=bool) for k in self.terms}
        self.terminated = np.zeros(num_envs, dtype=bool)
        self.truncated = np.zeros(num_envs, dtype=bool)

    def compute(self, env: CeerVectorEnv) -> tuple[np.ndarray, np.ndarray]:
        self.terminated[:] = False
        self.truncated[:] = False
        for name, term in self.terms.items():
            mask = np.asarray(term.func(env, **term.params), dtype=bool)
            self.masks[name][:] = mask
            if term.time_out:
                self.truncated |= mask
            else:
                self.terminated |= mask
        # a failed episode is a termination even if its time also ran out
        self.truncated &= ~self.terminated
        return self.terminated, self.truncated


class ObservationGroup:
    """One observation group: its terms concatenated into a float32 buffer."""

    def __init__(self, name: str, terms: Mapping[str, ObsTerm], env: CeerVectorEnv) -> None:
        self.name = name
        self.terms = dict(terms)
        self.histories: dict[str, np.ndarray] = {}
        self.slices: dict[str, slice] = {}
        self.widths: dict[str, int] = {}
        """Values per term and history step."""
        start = 0
        for tname, term in self.terms.items():
            sample = np.asarray(term.func(env, **term.params))
            width = int(np.prod(sample.shape[1:])) if sample.ndim > 1 else 1
            self.histories[tname] = np.zeros((env.num_envs, term.history, width), dtype=np.float32)
            self.slices[tname] = slice(start, start + term.history * width)
            self.widths[tname] = width
            start += term.history * width
        self.dim = start
        self.buffer = np.zeros((env.num_envs, self.dim), dtype=np.float32)
        """Concatenated observation, updated in place by :meth:`compute`. Shape: (num_envs, dim)"""

    def mirror(self) -> tuple[np.ndarray, np.ndarray]:
        """(perm, sign) of the group's left-right mirror (``ceer_envs.mirror``)."""
        return group_mirror(self.terms, self.widths, self.name)

    def compute(self, env: CeerVectorEnv, reset_ids: np.ndarray | None = None) -> np.ndarray:
        """Evaluate the terms; ``reset_ids`` have their histories filled with the new value."""
        n = env.num_envs
        for tname, term in self.terms.items():
            value = np.asarray(term.func(env, **term.params), dtype=np.float32).reshape(n, -1)
            if term.scale != 1.0:
                value = value * term.scale
            if env.obs_noise and term.noise_std > 0.0:
                value = value + env.rng.normal(0.0, term.noise_std, value.shape).astype(np.float32)
            hist = self.histories[tname]
            if term.history > 1:
                hist[:, 1:] = hist[:, :-1].copy()
            hist[:, 0] = value
            if reset_ids is not None and len(reset_ids) and term.history > 1:
                hist[reset_ids] = value[reset_ids, None, :]
            self.buffer[:, self.slices[tname]] = hist.reshape(n, -1)
        return self.buffer
