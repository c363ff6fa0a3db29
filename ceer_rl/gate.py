"""A command gate: the student controls while its root command is still, the walker while it travels.

Both policies read the same ``proprio`` and ``command_ee`` (the walker trains in the student's
format, ``stage=walker``), so one env's observations drive either; a walker with a gait clock also
reads ``gait_clock`` (the time), which the student's env then gives too (:func:`with_walker_clock`).
The gate reads only the command:
the walker's share of the action is a ramp of the root part's travel over the command's 1-s horizon
(``root_x``, ``root_y``: m) and of its turn (``root_yaw``: rad), each from 0 at the low end of its
band to 1 at the high end, the larger of the two:

    share = max(ramp(|(root_x, root_y)|, travel_m), ramp(|root_yaw|, turn_rad))
    action = (1 - share) * student(obs) + share * walker(obs)

A command file's root part shrinks as its clip slows down (it is the next second's motion), so the
walker is told to slow before it hands back, and the student takes over a robot that is standing.
Being a function of the current command only, the gate has no state: the exported graph of both
policies and the gate (:class:`GatedActions`, ``ceer-export onnx --walker``) needs no more inputs
than either (a clocked walker's clock among them).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch import nn

from ceer_envs.command import COLUMNS
from ceer_rl.config import to_dict

Policy = Callable[[dict[str, np.ndarray]], np.ndarray]
TRAVEL_COLUMNS = [COLUMNS.index("root_x"), COLUMNS.index("root_y")]
TURN_COLUMN = COLUMNS.index("root_yaw")
CLOCK_FIELD = "gait_clock_period_s"
"""The field of `task.observations` that gives a task the gait clock (`ceer_envs.mdp.gait`), which
a walker may read and the student does not: not compared by :func:`require_same_proprio`."""


@dataclass(frozen=True)
class GateCfg:
    """The bands (low, high) over which control passes from the student to the walker."""

    travel_m: tuple[float, float] = (0.05, 0.15)
    """The root command's travel over its horizon (m): at 0.05 m/s the student, at 0.15 m/s the walker."""
    turn_rad: tuple[float, float] = (0.1, 0.25)
    """The root command's turn over its horizon (rad)."""

    def __post_init__(self) -> None:
        for name in ("travel_m", "turn_rad"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not 0.0 <= lo < hi:
                raise ValueError(f"gate.{name}: {[lo, hi]}; expected a band [low, high] with 0 <= low < high")
            object.__setattr__(self, name, (lo, hi))


def _ramp(x: torch.Tensor, band: tuple[float, float]) -> torch.Tensor:
    lo, hi = band
    return ((x - lo) / (hi - lo)).clamp(0.0, 1.0)


def walker_share_t(command_ee: torch.Tensor, cfg: GateCfg = GateCfg()) -> torch.Tensor:
    """The walker's share (N,) in [0, 1] of the action for the EE-root commands (N, 16) (torch: the
    runtime gate and the exported graph compute it alike)."""
    travel = (command_ee[:, TRAVEL_COLUMNS] ** 2).sum(dim=1).sqrt()
    turn = command_ee[:, TURN_COLUMN].abs()
    return torch.maximum(_ramp(travel, cfg.travel_m), _ramp(turn, cfg.turn_rad))


def walker_share(command_ee: np.ndarray, cfg: GateCfg = GateCfg()) -> np.ndarray:
    """:func:`walker_share_t` of numpy commands (N, 16). Shape: (N,)"""
    command_ee = np.asarray(command_ee, dtype=np.float64)
    if command_ee.ndim != 2 or command_ee.shape[1] != len(COLUMNS):
        raise ValueError(f"walker_share: command_ee of shape {command_ee.shape}; expected (N, {len(COLUMNS)})")
    return walker_share_t(torch.from_numpy(command_ee), cfg).numpy()


class GatedPolicy:
    """``student`` and ``walker`` (numpy policies) blended by :func:`walker_share` of the
    observations' ``command_ee``. ``walker_steps`` / ``steps`` count the world-steps on which the
    walker had any share."""

    def __init__(self, student: Policy, walker: Policy, cfg: GateCfg = GateCfg()) -> None:
        self.student, self.walker, self.cfg = student, walker, cfg
        self.steps = 0
        self.walker_steps = 0

    def __call__(self, observations: dict[str, np.ndarray]) -> np.ndarray:
        share = walker_share(observations["command_ee"], self.cfg)
        self.steps += len(share)
        self.walker_steps += int(np.count_nonzero(share > 0.0))
        if not share.any():
            return self.student(observations)
        if (share == 1.0).all():
            return self.walker(observations)
        a_student, a_walker = self.student(observations), self.walker(observations)
        return (1.0 - share[:, None]) * a_student + share[:, None] * a_walker

    @property
    def walker_rate(self) -> float:
        """The share of world-steps the walker had a part in."""
        return self.walker_steps / max(self.steps, 1)


class GatedActions(nn.Module):
    """The gate as one module for export: ``proprio`` and ``command_ee`` in (and a clocked walker's
    ``gait_clock``, which only the walker reads), the blend of the two modules' mean actions out."""

    def __init__(self, student: nn.Module, walker: nn.Module, cfg: GateCfg = GateCfg()) -> None:
        super().__init__()
        self.student, self.walker, self.cfg = student, walker, cfg

    def forward(self, proprio: torch.Tensor, command_ee: torch.Tensor, *clock: torch.Tensor) -> torch.Tensor:
        share = walker_share_t(command_ee, self.cfg)[:, None]
        return (1.0 - share) * self.student(proprio, command_ee) + share * self.walker(proprio, command_ee, *clock)


def with_walker_clock(student_cfg: DictConfig, walker_cfg: DictConfig) -> DictConfig:
    """The student's run config, its env also giving the walker's gait clock (group ``gait_clock``)
    where the walker reads one; the student's own inputs do not change."""
    period = to_dict(walker_cfg.task).get("observations", {}).get(CLOCK_FIELD, 0.0)
    if not period:
        return student_cfg
    out = student_cfg.copy()
    OmegaConf.update(out, f"task.observations.{CLOCK_FIELD}", period, force_add=True)
    return out


def require_same_proprio(student: tuple[Path, DictConfig], walker: tuple[Path, DictConfig]) -> None:
    """Refuse a walker whose ``proprio`` settings (its ``task.observations``: the fields the walking
    and tracking tasks share, ``ceer_envs.tasks.common.ObservationsCfg``) differ from the student's:
    its observations would be laid out otherwise than the walker read them in training."""
    (s_ckpt, s_cfg), (w_ckpt, w_cfg) = student, walker
    s_obs, w_obs = (to_dict(c.task).get("observations", {}) for c in (s_cfg, w_cfg))
    diff = sorted(k for k in w_obs if k != CLOCK_FIELD and s_obs.get(k) != w_obs[k])
    if diff:
        raise ValueError(f"--walker {w_ckpt}: its task.observations differ from the student's ({s_ckpt}) in "
                         f"{diff}: {[w_obs.get(k) for k in diff]} against {[s_obs.get(k) for k in diff]}; "
                         "the gate needs a walker trained on the student's proprio settings")
