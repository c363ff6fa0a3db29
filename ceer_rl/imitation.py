"""PPO with an imitation stage: a policy that learns a teacher's actions on its own rollouts, then
fine-tunes by PPO, in one rsl-rl algorithm switched by ``imitation`` (the schedule's
``algo.algorithm.imitation``).

* ``imitation=True``: the policy acts (its own rollouts, DAgger-style) and learns the teacher's
  mean action on the states it visits, ``imitation_coef * |a - a_teacher|^2``, plus what a
  subclass adds (:meth:`ImitationPPO._aux_loss`: the student's estimators); the critic learns the
  returns meanwhile, so that PPO starts with a critic of the policy's own behaviour.
* ``imitation=False``: PPO, then one pass over the same minibatches of the subclass's losses plus
  ``ppo_imitation_coef`` times the imitation loss (0: none), which keeps the policy near the
  teacher where the teacher's answer can be learnt while PPO finds its own where it cannot.

Subclasses say who the teacher is (:meth:`ImitationPPO._imitation_loss`): the CEER student's is a
frozen copy of its own policy on the true groups (``ceer_rl.student.StudentPPO``), the walker's a
pretrained expert on its own observation group (``ceer_rl.walk_expert.ExpertImitationPPO``). Like
``ceer_rl.rsl_adapter``, this module reaches into rsl-rl.
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn as nn
from rsl_rl.algorithms import PPO
from tensordict import TensorDict


class ImitationPPO(PPO):
    """See the module docstring."""

    def __init__(self, actor, critic, storage, imitation: bool = False, imitation_coef: float = 1.0,
                 ppo_imitation_coef: float = 0.0, **kwargs) -> None:
        super().__init__(actor, critic, storage, **kwargs)
        self.imitation = bool(imitation)
        self.imitation_coef = float(imitation_coef)
        self.ppo_imitation_coef = float(ppo_imitation_coef)
        if self.ppo_imitation_coef < 0:
            raise ValueError(f"algo.algorithm.ppo_imitation_coef: {ppo_imitation_coef}; expected >= 0")

    # ----------------------------------------------------------------- what a subclass says
    def _context(self, obs: TensorDict) -> Any:
        """What the losses of one minibatch share (the student's estimates); None by default."""
        return None

    def _imitation_loss(self, obs: TensorDict, context: Any) -> torch.Tensor:
        """Mean squared distance of the policy's mean action to the teacher's."""
        raise NotImplementedError

    def _aux_loss(self, obs: TensorDict, context: Any) -> tuple[torch.Tensor | float, dict[str, float]]:
        """The subclass's own weighted losses and their logged parts; none by default."""
        return 0.0, {}

    has_aux_loss = False
    """Whether :meth:`_aux_loss` gives anything (else the pass after PPO runs only for
    ``ppo_imitation_coef`` > 0)."""

    # ----------------------------------------------------------------- the two stages
    def update(self) -> dict[str, float]:
        if self.imitation:
            return self._imitation_update()
        losses = super().update()  # clears only the storage's write cursor: the rollout is still there
        if self.has_aux_loss or self.ppo_imitation_coef > 0:
            losses.update(self._after_ppo_pass())
        return losses

    def _step(self, loss: torch.Tensor) -> None:
        self.optimizer.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(self.actor.parameters(), self.max_grad_norm)
        nn.utils.clip_grad_norm_(self.critic.parameters(), self.max_grad_norm)
        self.optimizer.step()

    @staticmethod
    def _accumulate(sums: dict[str, float], parts: dict[str, float]) -> None:
        for k, v in parts.items():
            sums[k] = sums.get(k, 0.0) + v

    def _imitation_update(self) -> dict[str, float]:
        sums: dict[str, float] = {}
        n = 0
        for batch in self.storage.mini_batch_generator(self.num_mini_batches, self.num_learning_epochs):
            obs = batch.observations
            context = self._context(obs)  # once: for the action and for the subclass's losses
            imitation = self._imitation_loss(obs, context)
            aux, parts = self._aux_loss(obs, context)
            value = (batch.returns - self.critic(obs)).pow(2).mean()
            self._step(self.imitation_coef * imitation + aux + self.value_loss_coef * value)
            self._accumulate(sums, {"imitation": imitation.item(), "value": value.item(), **parts})
            n += 1
        obs = self.storage.observations.flatten(0, 1)
        self.actor.update_normalization(obs)
        self.critic.update_normalization(obs)
        self.storage.clear()
        return {k: v / max(n, 1) for k, v in sums.items()}

    def _after_ppo_pass(self) -> dict[str, float]:
        sums: dict[str, float] = {}
        n = 0
        for batch in self.storage.mini_batch_generator(self.num_mini_batches, 1):
            obs = batch.observations
            context = self._context(obs)
            loss, parts = self._aux_loss(obs, context)
            if self.ppo_imitation_coef > 0:
                imitation = self._imitation_loss(obs, context)
                loss = loss + self.ppo_imitation_coef * imitation
                parts = {**parts, "imitation": imitation.item()}
            self._step(loss)
            self._accumulate(sums, parts)
            n += 1
        return {k: v / max(n, 1) for k, v in sums.items()}
