"""Pieces that several tasks share."""

from __future__ import annotations

from ceer_envs import mirror as mir
from ceer_envs.mdp import observations as obs
from ceer_envs.terms import ObsTerm


def proprio_group(joint_pos_history: int = 3, action_history: int = 2) -> dict[str, ObsTerm]:
    """``proprio`` (o_t of the paper): projected gravity, root angular velocity, joint
    positions over the last K steps, the last L actions; what the real robot measures."""
    return {
        "projected_gravity": ObsTerm(obs.projected_gravity, noise_std=0.05, mirror=mir.vectors),
        "root_ang_vel_b": ObsTerm(obs.root_ang_vel_b, noise_std=0.2, scale=0.25, mirror=mir.pseudovectors),
        "joint_pos_rel": ObsTerm(obs.joint_pos_rel, noise_std=0.01, history=joint_pos_history, mirror=mir.joints),
        "last_action": ObsTerm(obs.last_action, history=action_history, mirror=mir.joints),
    }
