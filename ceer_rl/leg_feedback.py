"""PPO with a supervised pull of the legs towards the reference's joints while the reference steps.

A teacher that has converged on stepping in place does not find the reference's stride by PPO's
small steps: rewards for the feet, the root and its velocity left its gait as it was
(docs/experiments/2026-12-21-travel-by-feet-and-lead.md). This gives the stride a direct gradient.
After PPO's update, one pass over the rollout regresses the policy's mean action on the leg joints
towards the action the rollout took, shifted by the joint error it left:

    target_j = mu_old_j + gain * clip((q_ref_j - q_j) / scale_j, -max_shift, max_shift)

(``scale_j``: the env's rad of joint target per unit action), so that a stiff joint drive
would close the error at the next step. Only samples whose reference legs move (mean |dq_ref/dt|
over the leg joints above ``min_ref_speed_rad_s``) count: while the reference stands, the legs
stay the policy's own (a push is stepped out of as before). The loss is the mean squared action
error over the counted samples and the leg joints, weighted by ``coef``.

``class_name: "ceer_rl.leg_feedback:LegFeedbackPPO"``; :func:`resolve_leg_feedback` gives it the
columns it reads from the env's observation layout. Like ``ceer_rl.rsl_adapter``, this module
reaches into rsl-rl's PPO.
"""

from __future__ import annotations

import copy
import re

import torch
import torch.nn as nn
from rsl_rl.algorithms import PPO
from tensordict import TensorDict

from ceer_envs.vector_env import CeerVectorEnv
from ceer_robots.g1 import JOINT_NAMES

LEG_JOINTS = r".*_(hip|knee|ankle)_.*"
"""The joints the feedback acts on by default (the legs' twelve)."""

LAYOUT_KEY = "leg_feedback_layout"
"""The algorithm config's key of the columns :func:`resolve_leg_feedback` fills in."""


def resolve_leg_feedback(train_cfg: dict, env: CeerVectorEnv) -> dict:
    """A copy of ``train_cfg`` whose :class:`LegFeedbackPPO` gets ``leg_feedback_layout``: the
    joints it acts on, their columns of ``proprio.joint_pos_rel`` (newest step),
    ``ref_joints.ref_joint_pos`` and ``ref_joints.ref_joint_vel`` (with its scale), and their
    action scales. Other algorithms' configs come back unchanged."""
    cfg = copy.deepcopy(train_cfg)
    alg = cfg.get("algorithm", {})
    if not str(alg.get("class_name", "")).endswith("LegFeedbackPPO"):
        return cfg
    pattern = alg.pop("leg_feedback_joints", LEG_JOINTS)
    names = JOINT_NAMES
    joints = [i for i, n in enumerate(names) if re.fullmatch(pattern, n)]
    if not joints:
        raise ValueError(f"algo.algorithm.leg_feedback_joints: {pattern!r} matches none of the joints "
                         f"{', '.join(names)}")
    layout = env.observation_layout()
    terms = {(g, t["term"]): t for g in ("proprio", "ref_joints") for t in layout.get(g, [])}
    need = (("proprio", "joint_pos_rel"), ("ref_joints", "ref_joint_pos"), ("ref_joints", "ref_joint_vel"))
    missing = [f"{g}.{t}" for g, t in need if (g, t) not in terms]
    if missing:
        raise ValueError(f"algo.algorithm.class_name: LegFeedbackPPO reads {', '.join(missing)}, which this "
                         f"task's observations lack (the tracking task's groups have them)")
    (q, q_ref, dq_ref) = (terms[k] for k in need)
    alg[LAYOUT_KEY] = {
        "joints": joints,
        "q": [q["start"] + j for j in joints],
        "q_ref": [q_ref["start"] + j for j in joints],
        "dq_ref": [dq_ref["start"] + j for j in joints],
        "dq_ref_scale": float(dq_ref["scale"]),
        "action_scale": [float(env.action_scale[j]) for j in joints],
    }
    return cfg


def feedback_targets(mu_old: torch.Tensor, q: torch.Tensor, q_ref: torch.Tensor, action_scale: torch.Tensor,
                     gain: float, max_shift: float) -> torch.Tensor:
    """The leg actions that would close the joint error: ``mu_old + gain * clip((q_ref - q) /
    action_scale, +-max_shift)``. Shapes: (B, J) each, ``action_scale`` (J,)."""
    return mu_old + gain * torch.clamp((q_ref - q) / action_scale, -max_shift, max_shift)


class LegFeedbackPPO(PPO):
    """rsl-rl's PPO and, after each update, the legs' feedback pass (module docstring)."""

    def __init__(self, actor, critic, storage, leg_feedback_coef: float = 1.0, leg_feedback_gain: float = 1.0,
                 leg_feedback_min_ref_speed_rad_s: float = 0.5, leg_feedback_max_shift: float = 0.5,
                 leg_feedback_layout: dict | None = None, **kwargs) -> None:
        super().__init__(actor, critic, storage, **kwargs)
        where = "algo.algorithm"
        if leg_feedback_layout is None:
            raise ValueError(f"{where}.{LAYOUT_KEY}: missing; LegFeedbackPPO is built through "
                             "ceer_rl.rsl_adapter.make_runner, which fills it from the env's layout")
        for name, value in (("leg_feedback_coef", leg_feedback_coef), ("leg_feedback_gain", leg_feedback_gain),
                            ("leg_feedback_min_ref_speed_rad_s", leg_feedback_min_ref_speed_rad_s),
                            ("leg_feedback_max_shift", leg_feedback_max_shift)):
            if not float(value) >= 0:
                raise ValueError(f"{where}.{name}: {value}; expected >= 0")
        self.coef = float(leg_feedback_coef)
        self.gain = float(leg_feedback_gain)
        self.min_ref_speed = float(leg_feedback_min_ref_speed_rad_s)
        self.max_shift = float(leg_feedback_max_shift)
        lay = leg_feedback_layout
        self.joints = torch.as_tensor(lay["joints"], dtype=torch.long)
        self.cols = {k: torch.as_tensor(lay[k], dtype=torch.long) for k in ("q", "q_ref", "dq_ref")}
        self.dq_ref_scale = float(lay["dq_ref_scale"])
        self.action_scale = torch.as_tensor(lay["action_scale"], dtype=torch.float32)

    def stepping(self, obs: TensorDict) -> torch.Tensor:
        """Which samples' reference legs move (mean |dq_ref/dt| over the joints, rad/s). Shape: (B,)"""
        speed = obs["ref_joints"][:, self.cols["dq_ref"]].abs().mean(dim=1) / self.dq_ref_scale
        return speed > self.min_ref_speed

    def feedback_loss(self, obs: TensorDict, mu_old: torch.Tensor) -> tuple[torch.Tensor, float]:
        """The feedback pass's loss on a batch (0 when no sample steps) and the share of samples
        that count."""
        mask = self.stepping(obs)
        if not bool(mask.any()):
            return torch.zeros(()), 0.0
        o = obs[mask]
        target = feedback_targets(mu_old[mask][:, self.joints], o["proprio"][:, self.cols["q"]],
                                  o["ref_joints"][:, self.cols["q_ref"]], self.action_scale, self.gain,
                                  self.max_shift)
        mean = self.actor(o)[:, self.joints]
        return torch.mean((mean - target) ** 2), float(mask.float().mean())

    def update(self) -> dict[str, float]:
        losses = super().update()  # clears only the storage's write cursor: the rollout is still there
        if self.coef == 0:
            return losses
        total, share, n = 0.0, 0.0, 0
        for batch in self.storage.mini_batch_generator(self.num_mini_batches, 1):
            loss, part = self.feedback_loss(batch.observations, batch.old_distribution_params[0])
            if part > 0:
                self.optimizer.zero_grad()
                (self.coef * loss).backward()
                nn.utils.clip_grad_norm_(self.actor.parameters(), self.max_grad_norm)
                self.optimizer.step()
            total, share, n = total + loss.item(), share + part, n + 1
        return {**losses, "leg_feedback": total / max(n, 1), "leg_feedback_share": share / max(n, 1)}


__all__ = ["LEG_JOINTS", "LegFeedbackPPO", "feedback_targets", "resolve_leg_feedback"]
