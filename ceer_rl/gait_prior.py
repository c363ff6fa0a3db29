"""A walker's actor with the gait clock's swing pattern built in: a trajectory generator plus a
learnt residual (after PMTG: Iscen et al., "Policies Modulating Trajectory Generators", 2018).

The actor's mean action is ``MLP(obs) + prior``. The prior is, while the command travels, the
swing pattern of ``ceer_envs.mdp.gait`` in action units: each foot's swing lift (a half sine over
its swing, 0 in stance) times its leg's joint offsets at the peak of the swing, plus, with a
stride, each foot's sweep under the hip at the velocity the command's arc gives
(``ceer_envs.mdp.gait.stride_offsets_rad``), divided by the env's action scale. So an untrained
walker already lifts its feet in the clock's rhythm and strides at the command, and the policy
learns to balance and steer on top of a step rather than to find a step from a stance
(docs/experiments/2026-12-24-gait-clock.md: on the clock's rewards alone it did not).

Actions the env holds at 0 (``task.held_joints``: a walker that acts on its legs alone) have a
mean of 0 here too, so the walker's graph holds them in an env that does not (the gate's), and the
MLP does not read those joints (their columns of the input are set to 0 before the normaliser): in
training they barely move, so the normaliser would blow up whatever pose the student leaves them in
when the gate hands over.

The prior reads the raw ``gait_clock`` (sin, cos of 2 pi phase) and the root part of the raw
``command_ee`` (it travels where root x, y or yaw is not 0, as the walking task's command does
exactly where its velocity is not 0). It has no parameters; its joint offsets and the stance
share are the config's (``algo.actor.gait_prior``, resolved against the env by
``ceer_rl.rsl_adapter.resolve_gait_prior``). Its ONNX form (:meth:`GaitPriorActor.as_onnx`) adds
the same prior, so exports, the gate and the deployment loop take it as any walker's actor.

Like ``ceer_rl.rsl_adapter``, this module reaches into rsl-rl (a subclass of its ``MLPModel``).
"""

from __future__ import annotations

import math

import torch
import torch.nn as nn
from rsl_rl.models import MLPModel
from tensordict import TensorDict

from ceer_envs.command import ROOT_HORIZON_S
from ceer_envs.mdp.gait import GAIT_CLOCK
from ceer_rl.gate import TRAVEL_COLUMNS, TURN_COLUMN

COMMAND = "command_ee"
ROOT_MOTION_COLUMNS = [*TRAVEL_COLUMNS, TURN_COLUMN]
"""The command's columns whose being non-zero means it travels (its root's motion: x, y, yaw)."""
STILL_TOLERANCE = 1e-6
"""|root motion| up to which the command stands still (m over the horizon, rad)."""


def _foot_phases_of_clock(clock: torch.Tensor) -> torch.Tensor:
    """Each foot's (left, right) phase in its cycle from the clock's (sin, cos). Shape: (N, 2)"""
    phase = torch.remainder(torch.atan2(clock[..., 0], clock[..., 1]) / (2.0 * math.pi), 1.0)
    return torch.stack([phase, torch.remainder(phase + 0.5, 1.0)], dim=-1)


def swing_lift_of_clock(clock: torch.Tensor, stance_share: float) -> torch.Tensor:
    """Each foot's (left, right) swing lift from the clock's (sin, cos): sin(pi s), s its progress
    through its swing, 0 in stance (``ceer_envs.mdp.gait.swing_lift`` of the clock's time).
    Shape: (N, 2)"""
    feet = _foot_phases_of_clock(clock)
    progress = torch.clamp((feet - stance_share) / (1.0 - stance_share), 0.0, 1.0)
    return torch.where(feet >= stance_share, torch.sin(math.pi * progress), torch.zeros_like(feet))


def stride_sweep_of_clock(clock: torch.Tensor, stance_share: float) -> torch.Tensor:
    """Each foot's (left, right) place along its stride from the clock's (sin, cos), -1 in front
    of the hip to +1 behind it (``ceer_envs.mdp.gait.stride_sweep`` of the clock's time). Shape: (N, 2)"""
    feet = _foot_phases_of_clock(clock)
    progress = torch.clamp((feet - stance_share) / (1.0 - stance_share), 0.0, 1.0)
    return torch.where(feet < stance_share, -1.0 + 2.0 * feet / stance_share, torch.cos(math.pi * progress))


def velocity_of_command(command: torch.Tensor, horizon_s: float = ROOT_HORIZON_S) -> torch.Tensor:
    """The heading-frame (vx, vy, yaw rate) whose arc over ``horizon_s`` is the command's root
    motion (``ceer_envs.command.velocity_from_root_motion``). Shape: (N, 3)"""
    m = command[..., [*TRAVEL_COLUMNS, TURN_COLUMN]]
    w = m[..., 2] / horizon_s
    wt = w * horizon_s
    small = wt.abs() < 1e-4
    safe = torch.where(small, torch.ones_like(w), w)
    a = torch.where(small, horizon_s * (1.0 - wt**2 / 6.0), torch.sin(wt) / safe)
    b = torch.where(small, w * horizon_s**2 / 2.0, (1.0 - torch.cos(wt)) / safe)
    det = a * a + b * b
    return torch.stack([(a * m[..., 0] + b * m[..., 1]) / det, (a * m[..., 1] - b * m[..., 0]) / det, w], dim=-1)


class GaitPrior(nn.Module):
    """(clock, command) -> the pattern's actions while the command travels: each foot's swing lift
    times ``swing_action`` (2, A) plus, where ``leg_length_m`` > 0, its stride (the amplitudes of the
    command's velocity, :func:`ceer_envs.mdp.gait.stride_amplitudes_rad`, times its sweep along the
    stride times ``stride_action`` (3 amplitudes, 2 feet, A): actions per radian). Shape: (N, A)

    :meth:`mean` puts an MLP's output and the pattern together into the actor's mean: while the
    command travels, each action with a ``residual_bound`` b > 0 takes b tanh(x / b) of the MLP's
    x (so that the MLP cannot cancel the pattern there), and held actions (``free_actions`` 0) are 0."""

    def __init__(self, swing_action: torch.Tensor, stance_share: float, residual_bound: torch.Tensor,
                 free_actions: torch.Tensor, stride_action: torch.Tensor, period_s: float,
                 leg_length_m: float) -> None:
        super().__init__()
        self.register_buffer("swing_action", swing_action.float(), persistent=False)  # (2, A)
        self.register_buffer("residual_bound", residual_bound.float(), persistent=False)  # (A,), 0: unbounded
        self.register_buffer("free_actions", free_actions.float(), persistent=False)  # (A,), 0: held
        self.register_buffer("stride_action", stride_action.float(), persistent=False)  # (3, 2, A)
        self.stance_share, self.period_s, self.leg_length_m = float(stance_share), float(period_s), float(leg_length_m)

    @staticmethod
    def travels(command: torch.Tensor) -> torch.Tensor:
        """Whether each command's root moves (N, 1)."""
        return (command[..., ROOT_MOTION_COLUMNS].abs() > STILL_TOLERANCE).any(dim=-1, keepdim=True)

    def stride(self, clock: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
        """The stride's actions (N, A) (whatever the command; :meth:`forward` gates them)."""
        v = velocity_of_command(command)
        half = 0.5 * self.stance_share * self.period_s
        amp = torch.stack([torch.asin(torch.clamp(v[..., 0] * half / self.leg_length_m, -1.0, 1.0)),
                           torch.asin(torch.clamp(v[..., 1] * half / self.leg_length_m, -1.0, 1.0)),
                           v[..., 2] * half], dim=-1)
        per_foot = amp.unsqueeze(-1) * stride_sweep_of_clock(clock, self.stance_share).unsqueeze(-2)  # (N, 3, 2)
        return per_foot.flatten(-2) @ self.stride_action.flatten(0, 1)

    def forward(self, clock: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
        pattern = swing_lift_of_clock(clock, self.stance_share) @ self.swing_action
        if self.leg_length_m > 0.0:
            pattern = pattern + self.stride(clock, command)
        return pattern * self.travels(command).to(clock.dtype)

    def mean(self, mlp_out: torch.Tensor, clock: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
        """The actor's mean from its MLP's output (N, A)."""
        bounded = self.residual_bound > 0.0
        b = torch.where(bounded, self.residual_bound, torch.ones_like(self.residual_bound))
        squashed = torch.where(bounded, b * torch.tanh(mlp_out / b), mlp_out)
        residual = torch.where(self.travels(command), squashed, mlp_out)
        return (residual + self(clock, command)) * self.free_actions

    def copy(self) -> GaitPrior:
        """A prior with the same settings (buffers cloned)."""
        return GaitPrior(self.swing_action.clone(), self.stance_share, self.residual_bound.clone(),
                         self.free_actions.clone(), self.stride_action.clone(), self.period_s, self.leg_length_m)


class GaitPriorActor(MLPModel):
    """rsl-rl's MLP actor whose mean is the MLP's output plus :class:`GaitPrior`'s
    (``class_name: "ceer_rl.gait_prior:GaitPriorActor"``). ``swing_action``: each foot's actions
    at the peak of its swing (2 rows of ``output_dim``); ``stance_share``: of a foot's cycle;
    ``held_actions``: the action indices whose mean is 0 (``algo.actor.held_joints``, resolved);
    ``ignored_inputs``: the columns of the concatenated input set to 0 (those joints' readings);
    ``residual_bound``: per action, the bound (action units, 0: none) on the MLP's part while the
    command travels (:meth:`GaitPrior.mean`); ``stride_action`` (3 amplitudes, 2 feet, A: actions per
    radian), ``period_s`` (the clock's) and ``stride_leg_length_m`` (0: none): the stride that carries
    the command's velocity (:class:`GaitPrior`)."""

    def __init__(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str, output_dim: int,
                 hidden_dims: tuple[int, ...] | list[int] = (256, 256, 256), activation: str = "elu",
                 obs_normalization: bool = False, distribution_cfg: dict | None = None,
                 swing_action: list[list[float]] | None = None, stance_share: float = 0.6,
                 held_actions: list[int] | tuple[int, ...] = (),
                 ignored_inputs: list[int] | tuple[int, ...] = (),
                 residual_bound: list[float] | None = None, stride_action: list | None = None,
                 period_s: float = 0.0, stride_leg_length_m: float = 0.0) -> None:
        groups = list(obs_groups[obs_set])
        missing = [g for g in (COMMAND, GAIT_CLOCK) if g not in groups]
        if missing:
            raise ValueError(f"GaitPriorActor: obs_groups.{obs_set} is {groups}; the prior reads {missing} too "
                             f"(task.observations.gait_clock_period_s > 0 gives {GAIT_CLOCK})")
        swing = torch.as_tensor(swing_action if swing_action is not None else [], dtype=torch.float32)
        if swing.shape != (2, output_dim):
            raise ValueError(f"GaitPriorActor: swing_action has shape {tuple(swing.shape)}; expected (2, {output_dim}) "
                             "(algo.actor.gait_prior resolved by ceer_rl.rsl_adapter.resolve_gait_prior)")
        super().__init__(obs, obs_groups, obs_set, output_dim, hidden_dims, activation, obs_normalization,
                         distribution_cfg)
        if self.distribution is not None and self.distribution.input_dim != output_dim:
            raise ValueError(f"GaitPriorActor: the distribution {type(self.distribution).__name__} reads "
                             f"{self.distribution.input_dim} numbers per action set; the prior adds to a mean "
                             f"of {output_dim}")
        held = sorted({int(i) for i in held_actions})
        if any(not 0 <= i < output_dim for i in held):
            raise ValueError(f"GaitPriorActor: held_actions {held}; expected indices of the {output_dim} actions")
        free = torch.ones(output_dim)
        free[held] = 0.0
        bound = torch.as_tensor(residual_bound if residual_bound is not None else [0.0] * output_dim,
                                dtype=torch.float32)
        if bound.shape != (output_dim,) or not bool(torch.all(bound >= 0.0)):
            raise ValueError(f"GaitPriorActor: residual_bound {bound.tolist()}; expected {output_dim} bounds >= 0 "
                             "(0: unbounded)")
        ignored = sorted({int(i) for i in ignored_inputs})
        if any(not 0 <= i < self.obs_dim for i in ignored):
            raise ValueError(f"GaitPriorActor: ignored_inputs {ignored}; expected columns of its {self.obs_dim} inputs")
        read = torch.ones(self.obs_dim)
        read[ignored] = 0.0
        self.register_buffer("read_inputs", read, persistent=False)
        stride = torch.as_tensor(stride_action if stride_action is not None else [[[0.0] * output_dim] * 2] * 3,
                                 dtype=torch.float32)
        if stride.shape != (3, 2, output_dim):
            raise ValueError(f"GaitPriorActor: stride_action has shape {tuple(stride.shape)}; expected "
                             f"(3, 2, {output_dim}) (algo.actor.gait_prior resolved by "
                             "ceer_rl.rsl_adapter.resolve_gait_prior)")
        if stride_leg_length_m < 0.0 or (stride_leg_length_m > 0.0 and not period_s > 0.0):
            raise ValueError(f"GaitPriorActor: stride_leg_length_m {stride_leg_length_m}, period_s {period_s}; "
                             "expected a length >= 0 (m; 0: no stride) and, with a stride, the clock's period > 0 (s)")
        self.prior = GaitPrior(swing, stance_share, bound, free, stride, period_s, stride_leg_length_m)
        self.input_slices, start = {}, 0
        for g in self.obs_groups:
            self.input_slices[g] = slice(start, start + int(obs[g].shape[-1]))
            start += int(obs[g].shape[-1])

    def _read_input(self, obs: TensorDict) -> torch.Tensor:
        """The groups side by side, the ignored columns set to 0 (what the normaliser and MLP see)."""
        return torch.cat([obs[g] for g in self.obs_groups], dim=-1) * self.read_inputs

    def get_latent(self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state=None) -> torch.Tensor:
        return self.obs_normalizer(self._read_input(obs))

    def update_normalization(self, obs: TensorDict) -> None:
        if self.obs_normalization:
            self.obs_normalizer.update(self._read_input(obs))

    def forward(self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state=None,
                stochastic_output: bool = False) -> torch.Tensor:
        if masks is not None:
            raise ValueError("GaitPriorActor: padded (recurrent) batches are not supported")
        mean = self.prior.mean(self.mlp(self.get_latent(obs)), obs[GAIT_CLOCK], obs[COMMAND])
        if self.distribution is None:
            return mean
        if stochastic_output:
            self.distribution.update(mean)
            return self.distribution.sample()
        return self.distribution.deterministic_output(mean)

    def as_onnx(self) -> nn.Module:
        return _ConcatenatedGaitPriorActor(self)

    def as_jit(self) -> nn.Module:
        return _ConcatenatedGaitPriorActor(self)


class _ConcatenatedGaitPriorActor(nn.Module):
    """The actor on its groups side by side (rsl-rl's export form): ``obs -> mean actions``."""

    is_recurrent: bool = False

    def __init__(self, actor: GaitPriorActor) -> None:
        super().__init__()
        self.policy = MLPModel.as_onnx(actor)
        self.prior = actor.prior.copy()
        self.register_buffer("read_inputs", actor.read_inputs.clone(), persistent=False)
        self.clock = actor.input_slices[GAIT_CLOCK]
        self.command = actor.input_slices[COMMAND]
        self.input_size = actor.obs_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.prior.mean(self.policy(x * self.read_inputs), x[..., self.clock], x[..., self.command])

    def get_dummy_inputs(self) -> tuple[torch.Tensor]:
        return (torch.zeros(1, self.input_size),)

    @property
    def input_names(self) -> list[str]:
        return ["obs"]

    @property
    def output_names(self) -> list[str]:
        return ["actions"]
