"""The CEER student's model (paper III-B): estimators that give the teacher's policy its inputs.

The student observes only ``proprio`` (o_t) and ``command_ee`` (c_S). Two estimators rebuild what
the teacher saw: f_q(o_t, c_S) the reference joints ``ref_joints`` (c_T) and f_p(o_t) the
``privileged`` state (o_p). The policy MLP keeps the teacher's exact input layout
(``ref_joints``, ``proprio``, ``privileged``), its observation normaliser and its weights, so the
student starts as the teacher run on estimates, and both stages fine-tune from there.

:class:`EERootStudent` is an rsl-rl ``MLPModel`` (``class_name: "ceer_rl.student:EERootStudent"``)
whose ``obs_groups`` set lists the student's inputs; the groups it estimates travel in the rollout
storage as labels (:meth:`EERootStudent.estimator_losses`). Like ``ceer_rl.rsl_adapter``, this
module reaches into rsl-rl; nothing else does.
"""

from __future__ import annotations

import torch
import torch.nn as nn
from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP, EmpiricalNormalization
from tensordict import TensorDict

TEACHER_GROUPS = ("ref_joints", "proprio", "privileged")
"""The teacher's input layout, in order."""
ESTIMATOR_INPUTS = {"ref_joints": ("proprio", "command_ee"), "privileged": ("proprio",)}
"""What each estimator reads: f_q (``ref_joints``) and f_p (``privileged``)."""
ESTIMATOR_PREFIX = ("estimators.", "input_normalizer.")
"""The student's own parameters; the teacher's checkpoint has everything else."""


class EERootStudent(MLPModel):
    """Student inputs -> estimators -> the teacher's normaliser and MLP -> actions."""

    def __init__(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str, output_dim: int,
                 hidden_dims: tuple[int, ...] | list[int] = (256, 256, 128), activation: str = "elu",
                 obs_normalization: bool = True, distribution_cfg: dict | None = None,
                 estimator_hidden_dims: tuple[int, ...] | list[int] = (512, 256)) -> None:
        missing = [g for g in (*TEACHER_GROUPS, "command_ee") if g not in obs.keys()]
        if missing:
            raise ValueError(f"EERootStudent: the env has no observation group(s) {missing}; it needs "
                             f"{', '.join((*TEACHER_GROUPS, 'command_ee'))} (CEER/G1Track-v0)")
        inputs = list(obs_groups[obs_set])
        if sorted(inputs) != ["command_ee", "proprio"]:
            raise ValueError(f"EERootStudent: obs_groups.{obs_set} is {inputs}; expected [proprio, command_ee]")
        self.teacher_dims = {g: int(obs[g].shape[-1]) for g in TEACHER_GROUPS}
        super().__init__(obs, obs_groups, obs_set, output_dim, hidden_dims, activation, obs_normalization,
                         distribution_cfg)
        # the student's own inputs, normalised before the estimators (the teacher's normaliser
        # ``obs_normalizer`` is over the teacher's layout and keeps the teacher's statistics)
        self.input_groups = inputs
        self.input_slices, start = {}, 0
        for g in inputs:
            self.input_slices[g] = slice(start, start + int(obs[g].shape[-1]))
            start += int(obs[g].shape[-1])
        self.input_normalizer = EmpiricalNormalization(start) if obs_normalization else nn.Identity()
        self.estimators = nn.ModuleDict({
            target: MLP(sum(int(obs[g].shape[-1]) for g in reads), self.teacher_dims[target],
                        estimator_hidden_dims, activation)
            for target, reads in ESTIMATOR_INPUTS.items()})

    # -- rsl-rl's MLPModel hooks
    def _get_obs_dim(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str) -> tuple[list[str], int]:
        """The student's groups, and the teacher's input size (what the normaliser and MLP take)."""
        return list(obs_groups[obs_set]), sum(self.teacher_dims.values())

    def get_latent(self, obs: TensorDict, masks=None, hidden_state=None) -> torch.Tensor:
        return self.obs_normalizer(self.teacher_input(obs))

    def update_normalization(self, obs: TensorDict) -> None:
        """Only the student's input statistics move; the teacher's normaliser stays the teacher's."""
        if self.obs_normalization:
            self.input_normalizer.update(torch.cat([obs[g] for g in self.input_groups], dim=-1))

    # -- the estimators
    def estimates(self, obs: TensorDict) -> dict[str, torch.Tensor]:
        """f_q's ``ref_joints`` and f_p's ``privileged``, in the groups' own units."""
        x = self.input_normalizer(torch.cat([obs[g] for g in self.input_groups], dim=-1))
        out = {}
        for target, reads in ESTIMATOR_INPUTS.items():
            out[target] = self.estimators[target](torch.cat([x[..., self.input_slices[g]] for g in reads], dim=-1))
        return out

    def teacher_input(self, obs: TensorDict, estimates: dict[str, torch.Tensor] | None = None) -> torch.Tensor:
        """The teacher's input vector: the estimated groups where the student has no observation."""
        est = self.estimates(obs) if estimates is None else estimates
        return torch.cat([est[g] if g in est else obs[g] for g in TEACHER_GROUPS], dim=-1)

    def estimator_losses(self, obs: TensorDict) -> dict[str, torch.Tensor]:
        """Mean squared error of each estimate against the true group, in the teacher's normalised
        units (each number weighs as much as it does for the teacher's policy)."""
        est = self.estimates(obs)
        estimated = self.obs_normalizer(self.teacher_input(obs, est))
        true = self.obs_normalizer(torch.cat([obs[g] for g in TEACHER_GROUPS], dim=-1))
        losses, start = {}, 0
        for g in TEACHER_GROUPS:
            width = self.teacher_dims[g]
            if g in est:
                losses[g] = torch.mean((estimated[:, start:start + width] - true[:, start:start + width]) ** 2)
            start += width
        return losses

    # -- starting from the teacher
    def load_teacher(self, teacher_actor_state: dict[str, torch.Tensor]) -> None:
        """Copy a teacher actor's state (``actor_state_dict``: normaliser, MLP, std) into the student.
        Only the student's own parameters (estimators, input normaliser) may be left; anything else
        missing or unexpected means the teacher's layout differs, which is an error."""
        try:
            result = self.load_state_dict(teacher_actor_state, strict=False)
        except RuntimeError as exc:  # a tensor of another shape
            raise ValueError(f"load_teacher: the teacher's actor does not fit the student's policy: "
                             f"{str(exc).splitlines()[-1].strip()}") from None
        missing = [k for k in result.missing_keys if not k.startswith(ESTIMATOR_PREFIX)]
        if missing or result.unexpected_keys:
            raise ValueError(f"load_teacher: the teacher's actor does not fit the student's policy: missing "
                             f"{missing}, unexpected {list(result.unexpected_keys)}")
