"""The CEER student's model (paper III-B): estimators that give the teacher's policy its inputs.

The student observes only ``proprio`` (o_t) and ``command_ee`` (c_S). Two estimators rebuild what
the teacher saw: f_q(o_t, c_S) the reference joints ``ref_joints`` (c_T) and f_p(o_t) the
``privileged`` state (o_p). The policy MLP keeps the teacher's exact input layout
(``ref_joints``, ``proprio``, ``privileged``), its observation normaliser and its weights, so the
student starts as the teacher run on estimates, and both stages fine-tune from there.

Some of what the estimators rebuild is beyond what the student can sense (the spring force acts
before the robot has moved; docs/experiments/2026-12-18-student-force-estimate.md).
``unsensed_index`` names those positions of the teacher's input: the policy reads them at the
teacher's mean (0 after its normaliser) instead of the estimate, which the estimator still learns
as a label.

:class:`EERootStudent` is an rsl-rl ``MLPModel`` (``class_name: "ceer_rl.student:EERootStudent"``)
whose ``obs_groups`` set lists the student's inputs; the groups it estimates travel in the rollout
storage as labels (:meth:`EERootStudent.estimator_losses`). Like ``ceer_rl.rsl_adapter``,
``ceer_rl.imitation`` and ``ceer_rl.walk_expert``, this module reaches into rsl-rl; nothing else does.
"""

from __future__ import annotations

import copy

import torch
import torch.nn as nn
from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP, EmpiricalNormalization
from tensordict import TensorDict

from ceer_rl.imitation import ImitationPPO

TEACHER_GROUPS = ("ref_joints", "proprio", "privileged")
"""The teacher's input layout, in order."""
ESTIMATOR_INPUTS = {"ref_joints": ("proprio", "command_ee"), "privileged": ("proprio",)}
"""What each estimator reads: f_q (``ref_joints``) and f_p (``privileged``)."""
ESTIMATOR_PREFIX = ("estimators.", "input_normalizer.")
"""The student's own parameters; the teacher's checkpoint has everything else."""


def labelling_teacher_state(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The part of a frozen labelling teacher's state (an ``EERootStudent``'s) that labels: the
    teacher's normaliser, MLP and action noise; its copy of the estimators never runs."""
    return {k: v for k, v in state.items() if not k.startswith(ESTIMATOR_PREFIX)}


def teacher_spans(dims: dict[str, int]) -> dict[str, slice]:
    """Where each group of ``TEACHER_GROUPS`` (``dims``: its width) sits in the teacher's input."""
    spans, start = {}, 0
    for g in TEACHER_GROUPS:
        spans[g] = slice(start, start + dims[g])
        start += dims[g]
    return spans


class EERootStudent(MLPModel):
    """Student inputs -> estimators -> the teacher's normaliser and MLP -> actions."""

    def __init__(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str, output_dim: int,
                 hidden_dims: tuple[int, ...] | list[int] = (256, 256, 128), activation: str = "elu",
                 obs_normalization: bool = True, distribution_cfg: dict | None = None,
                 estimator_hidden_dims: tuple[int, ...] | list[int] = (512, 256),
                 unsensed_index: list[int] | None = None) -> None:
        missing = [g for g in (*TEACHER_GROUPS, "command_ee") if g not in obs.keys()]
        if missing:
            raise ValueError(f"EERootStudent: the env has no observation group(s) {missing}; it needs "
                             f"{', '.join((*TEACHER_GROUPS, 'command_ee'))} (CEER/G1EERoot-v0)")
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
        # 1 where the policy reads its input, 0 at the unsensed positions of the estimated groups
        # (in the teacher's normalised units: its mean); not saved, the config says it
        spans, width = teacher_spans(self.teacher_dims), sum(self.teacher_dims.values())
        estimated = {i for g in ESTIMATOR_INPUTS for i in range(spans[g].start, spans[g].stop)}
        unsensed = sorted({int(i) for i in (unsensed_index or [])})
        if not set(unsensed) <= estimated:
            raise ValueError(f"EERootStudent: unsensed_index {sorted(set(unsensed) - estimated)} are not positions "
                             f"of an estimated group ({', '.join(ESTIMATOR_INPUTS)}) in the teacher's "
                             f"{width} inputs")
        sensed = torch.ones(width)
        sensed[unsensed] = 0.0
        self.register_buffer("sensed", sensed, persistent=False)
        self.true_groups: tuple[str, ...] = ()  # evaluation only: groups read true, not estimated
        self.estimators = nn.ModuleDict({
            target: MLP(sum(int(obs[g].shape[-1]) for g in reads), self.teacher_dims[target],
                        estimator_hidden_dims, activation)
            for target, reads in ESTIMATOR_INPUTS.items()})

    # -- rsl-rl's MLPModel hooks
    def _get_obs_dim(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str) -> tuple[list[str], int]:
        """The student's groups, and the teacher's input size (what the normaliser and MLP take)."""
        return list(obs_groups[obs_set]), sum(self.teacher_dims.values())

    def get_latent(self, obs: TensorDict, masks=None, hidden_state=None) -> torch.Tensor:
        return self.policy_latent(obs)

    def update_normalization(self, obs: TensorDict) -> None:
        """Only the student's input statistics move; the teacher's normaliser stays the teacher's."""
        if self.obs_normalization:
            self.input_normalizer.update(torch.cat([obs[g] for g in self.input_groups], dim=-1))

    # -- the estimators
    def estimates(self, obs: TensorDict) -> dict[str, torch.Tensor]:
        """f_q's ``ref_joints`` and f_p's ``privileged``, in the groups' own units; the groups of
        ``true_groups`` (:meth:`read_true_groups`) are the observation's own."""
        x = self.input_normalizer(torch.cat([obs[g] for g in self.input_groups], dim=-1))
        out = {}
        for target, reads in ESTIMATOR_INPUTS.items():
            out[target] = self.estimators[target](torch.cat([x[..., self.input_slices[g]] for g in reads], dim=-1))
        for g in self.true_groups:
            out[g] = obs[g]
        return out

    def read_true_groups(self, groups: list[str] | tuple[str, ...]) -> None:
        """Evaluation: the policy reads these estimated groups true, as the teacher does (how far
        the policy has adapted to its estimators' errors; not an upper bound, as it was trained on them)."""
        unknown = sorted(set(groups) - set(ESTIMATOR_INPUTS))
        if unknown:
            raise ValueError(f"--true-groups: {unknown} are not estimated groups; expected some of "
                             f"{', '.join(ESTIMATOR_INPUTS)}")
        self.true_groups = tuple(dict.fromkeys(groups))

    def teacher_input(self, obs: TensorDict, estimates: dict[str, torch.Tensor] | None = None) -> torch.Tensor:
        """The teacher's input vector: the estimated groups where the student has no observation."""
        est = self.estimates(obs) if estimates is None else estimates
        return torch.cat([est[g] if g in est else obs[g] for g in TEACHER_GROUPS], dim=-1)

    def policy_latent(self, obs: TensorDict, estimates: dict[str, torch.Tensor] | None = None) -> torch.Tensor:
        """What the student's policy MLP reads: the normalised teacher input, the unsensed
        positions at the teacher's mean."""
        return self.obs_normalizer(self.teacher_input(obs, estimates)) * self.sensed

    def student_action_mean(self, obs: TensorDict, estimates: dict[str, torch.Tensor] | None = None
                            ) -> torch.Tensor:
        """The student's mean action (on its estimates)."""
        return self.distribution.deterministic_output(self.mlp(self.policy_latent(obs, estimates)))

    def action_mean(self, teacher_input: torch.Tensor) -> torch.Tensor:
        """The policy's mean action for a whole teacher-layout input (e.g. the true groups, as the
        labelling teacher reads them; nothing held at the mean)."""
        return self.distribution.deterministic_output(self.mlp(self.obs_normalizer(teacher_input)))

    def true_teacher_input(self, obs: TensorDict) -> torch.Tensor:
        return torch.cat([obs[g] for g in TEACHER_GROUPS], dim=-1)

    def estimator_losses(self, obs: TensorDict, estimates: dict[str, torch.Tensor] | None = None
                         ) -> dict[str, torch.Tensor]:
        """Mean squared error of each estimate (default: computed here) against the true group, in
        the teacher's normalised units (each number weighs as much as it does for the teacher's policy)."""
        est = self.estimates(obs) if estimates is None else estimates
        estimated = self.obs_normalizer(self.teacher_input(obs, est))
        true = self.obs_normalizer(self.true_teacher_input(obs))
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


class StudentPPO(ImitationPPO):
    """Both stages of the student's training (``ceer_rl.imitation.ImitationPPO``, switched by
    ``imitation``), with the estimator losses (``estimator_coef`` times them) in both: in stage 1
    beside the imitation loss, in stage 2 in the pass after PPO.

    The teacher is a frozen copy of the student's policy as it was initialised from the teacher's
    checkpoint (:meth:`init_from_teacher`), fed the true groups; checkpoints keep it
    (``teacher_state_dict``, without the copy's estimators: :func:`labelling_teacher_state`), so a
    resumed run labels with the same teacher.
    """

    has_aux_loss = True

    def __init__(self, actor, critic, storage, imitation: bool = False, imitation_coef: float = 1.0,
                 estimator_coef: float = 1.0, ppo_imitation_coef: float = 0.0, **kwargs) -> None:
        if not isinstance(actor, EERootStudent):
            raise ValueError(f"StudentPPO: the actor is a {type(actor).__name__}; expected "
                             "ceer_rl.student:EERootStudent")
        super().__init__(actor, critic, storage, imitation=imitation, imitation_coef=imitation_coef,
                         ppo_imitation_coef=ppo_imitation_coef, **kwargs)
        self.estimator_coef = float(estimator_coef)
        self.teacher = self._frozen_copy(self._raw_actor)

    @staticmethod
    def _frozen_copy(actor: EERootStudent) -> EERootStudent:
        teacher = copy.deepcopy(actor).eval()
        for p in teacher.parameters():
            p.requires_grad_(False)
        return teacher

    def init_from_teacher(self, state: dict) -> None:
        """Start from a teacher's checkpoint: its actor into the student's policy (the estimators
        start fresh), its critic as the critic, and the frozen labelling teacher."""
        self._raw_actor.load_teacher(state["actor_state_dict"])
        self._raw_critic.load_state_dict(state["critic_state_dict"])
        self.teacher = self._frozen_copy(self._raw_actor)

    def _context(self, obs: TensorDict) -> dict[str, torch.Tensor]:
        return self.actor.estimates(obs)  # once: for the action and for the estimator losses

    def _aux_loss(self, obs: TensorDict, estimates: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        losses = self.actor.estimator_losses(obs, estimates)
        return self.estimator_coef * sum(losses.values()), {f"estimator_{g}": v.item() for g, v in losses.items()}

    def _imitation_loss(self, obs: TensorDict, est: dict[str, torch.Tensor]) -> torch.Tensor:
        """Mean squared distance of the student's mean action (on its estimates ``est``) to the
        labelling teacher's (on the true groups)."""
        with torch.no_grad():
            target = self.teacher.action_mean(self.teacher.true_teacher_input(obs))
        return torch.mean((self.actor.student_action_mean(obs, est) - target) ** 2)

    def save(self) -> dict:
        return {**super().save(), "teacher_state_dict": labelling_teacher_state(self.teacher.state_dict())}

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        """A student checkpoint (with its labelling teacher), or a teacher's, which only initialises
        the student (:meth:`init_from_teacher`; the iteration count stays the student run's)."""
        if "teacher_state_dict" not in loaded_dict and not any(
                k.startswith("estimators.") for k in loaded_dict.get("actor_state_dict", {})):
            self.init_from_teacher(loaded_dict)
            return False
        iteration = super().load(loaded_dict, load_cfg, strict)
        if "teacher_state_dict" in loaded_dict:  # (saves before 2026-12-21 hold its estimators too)
            self.teacher.load_teacher(loaded_dict["teacher_state_dict"])
        return iteration


class StudentPolicy(nn.Module):
    """The whole student for export: ``proprio`` and ``command_ee`` in, the 29 mean actions out
    (input normaliser, both estimators, the teacher-layout normaliser and the policy MLP)."""

    def __init__(self, student: EERootStudent) -> None:
        super().__init__()
        if student.input_groups != ["proprio", "command_ee"]:
            raise ValueError(f"StudentPolicy: the student reads {student.input_groups}; export expects "
                             "[proprio, command_ee]")
        self.student = copy.deepcopy(student).eval()

    def forward(self, proprio: torch.Tensor, command_ee: torch.Tensor) -> torch.Tensor:
        obs = {"proprio": proprio, "command_ee": command_ee}  # the groups by name, as a TensorDict gives them
        return self.student.student_action_mean(obs)
