"""The tracking task's evaluation variant and the env's typed read-out.

Evaluation plays chosen clips from their start, as recorded (unless asked), one episode
each, with no randomisation and no observation noise; only a fall (``FALL_TERMS``, or an unstable
simulation) ends an episode early, and the disturbances are one of ``PUSH_MODES``. Its push
protocol is fixed (``EVAL_FORCE_MODE_PROBS``, ``EVAL_PUSHES``), whatever a policy trained with, so
numbers compare across checkpoints.

:func:`readout` gives what an evaluator measures, per world, as named arrays; the other functions
drive the evaluation (clip playlists, probe forces) and read the adaptive sampling bins. Code
outside ``ceer_envs`` uses these instead of the env's components or simulation arrays.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np
from ceer_envs.mdp import state
from ceer_envs.mdp.events import PUSH_EVENT
from ceer_envs.mdp.forces import POINT_NAMES, ForceCfg
from ceer_envs.motion.library import bin_group_index, group_share_indices, start_probabilities
from ceer_envs.tasks.common import PushCfg
from ceer_envs.tasks.track_cfg import FALL_TERMS, MotionCfg, TrackTaskCfg

if TYPE_CHECKING:
    from ceer_envs.vector_env import CeerVectorEnv

PUSH_MODES = ("off", "default", "springs", "kicks")
"""off: no disturbance; default: the spring forces at the hands and torso and the pelvis kicks;
springs / kicks: only one of the two."""
EVAL_FORCE_MODE_PROBS = (0.1, 0.2, 0.2, 0.25, 0.25)
"""The springs' modes none / left / right / both / partial in evaluation (the other spring
settings are ForceCfg's defaults)."""
EVAL_PUSHES = PushCfg(speed_m_s=0.5, interval_s=(4.0, 8.0))
"""The pelvis kicks in evaluation."""
HANDS = ("left_hand", "right_hand")
HAND_BODIES = ("left_wrist_yaw_link", "right_wrist_yaw_link")
"""The bodies whose orientation is the hands' (the EE sites sit on them)."""
CLIP_END = "clip_end"
"""End reason of an episode that did not fail (the clip's end, or still running)."""
UNSTABLE = "unstable"


def evaluation_task(cfg: TrackTaskCfg, motions: list[str | Path], pushes: str = "default",
                    playback_rate: float = 1.0) -> TrackTaskCfg:
    """``cfg`` made into its evaluation variant on the clips ``motions`` (see the module docstring);
    ``playback_rate`` below 1 plays them slowed down, as a run's curriculum phase trained on them."""
    if pushes not in PUSH_MODES:
        raise ValueError(f"--pushes {pushes}: expected one of {', '.join(PUSH_MODES)}")
    return dataclasses.replace(
        cfg,
        motion=dataclasses.replace(cfg.motion, motions=[str(m) for m in motions], extra_motions=[], split=None,
                                   mirrored=False, bin_failures=None, bin_group_shares={},
                                   playback_rate=playback_rate),
        forces=ForceCfg(enabled=pushes in ("default", "springs"), mode_probs=EVAL_FORCE_MODE_PROBS),
        pushes=dataclasses.replace(EVAL_PUSHES, speed_m_s=EVAL_PUSHES.speed_m_s if pushes in ("default", "kicks")
                                   else 0.0),
        randomization=dataclasses.replace(cfg.randomization, enabled=False),
        observations=dataclasses.replace(cfg.observations, noise=False),
        terminations=dataclasses.replace(cfg.terminations, tracking_error=False),
        episode_length_s=1e6,  # the clip's end ends an episode
    )


@dataclass(frozen=True)
class TrackingReadout:
    """What the tracking task measures at the current step, per world (N worlds)."""

    hand_pos_w: np.ndarray
    """EE sites of (left, right) hand, world frame (m). Shape: (N, 2, 3)"""
    hand_target_w: np.ndarray
    """The hands' impedance targets x_imp = x_ref + F/Kp, world frame (m). Shape: (N, 2, 3)"""
    hand_quat_w: np.ndarray
    """Orientation of the hands' bodies (w, x, y, z). Shape: (N, 2, 4)"""
    hand_ref_quat_w: np.ndarray
    """The reference's orientation of the same bodies. Shape: (N, 2, 4)"""
    spring_force_w: np.ndarray
    """Force applied at each push point (POINT_NAMES), world frame (N). Shape: (N, 3, 3)"""
    impedance_pos_w: np.ndarray
    """Impedance target of each push point, world frame (m). Shape: (N, 3, 3)"""
    heading_yaw_rad: np.ndarray
    """Yaw of the pelvis. Shape: (N,)"""
    pelvis_pos_w: np.ndarray
    """Shape: (N, 3)"""
    pelvis_quat_w: np.ndarray
    """Shape: (N, 4)"""
    pelvis_height_m: np.ndarray
    ref_pelvis_height_m: np.ndarray
    """The (anchored) reference pelvis's height. Shape: (N,)"""
    joint_pos_rad: np.ndarray
    ref_joint_pos_rad: np.ndarray
    """The reference's joint positions. Shape: (N, 29)"""
    kicked: np.ndarray
    """The pelvis was kicked at this step. Shape: (N,)"""
    push_point_pos_w: np.ndarray
    """The push points (POINT_NAMES: left hand, right hand, torso), world frame (m). Shape: (N, 3, 3)"""
    qpos: np.ndarray
    """The robot's generalised coordinates (free-joint pelvis, then the joints). Shape: (N, 36)"""

    @property
    def hand_pos_err_m(self) -> np.ndarray:
        """|hand - impedance target|. Shape: (N, 2)"""
        return np.linalg.norm(self.hand_pos_w - self.hand_target_w, axis=-1)

    @property
    def hand_rot_err_rad(self) -> np.ndarray:
        """Geodesic angle between each hand's orientation and the reference's. Shape: (N, 2)"""
        return hand_rot_errors_rad(self.hand_quat_w, self.hand_ref_quat_w)


def hand_rot_errors_rad(hand_quat_w: np.ndarray, target_quat_w: np.ndarray) -> np.ndarray:
    """Geodesic angle between orientations and their targets (..., 4) -> (...)."""
    rel = math_np.quat_mul(math_np.quat_conj(hand_quat_w), target_quat_w)
    return np.linalg.norm(math_np.quat_to_rotvec(rel), axis=-1)


def readout(env: CeerVectorEnv) -> TrackingReadout:
    """The tracking task's measurements at the current step (:class:`TrackingReadout`)."""
    motion, forces = env.components["motion"], env.components["forces"]
    hands = [POINT_NAMES.index(h) for h in HANDS]
    body = np.array([env.model.body(b).id for b in HAND_BODIES])
    kicked = env.events_fired.get(PUSH_EVENT)
    return TrackingReadout(
        hand_pos_w=forces.point_pos_w(env)[:, hands].copy(),
        hand_target_w=forces.x_imp_w[:, hands].copy(),
        hand_quat_w=env.sim.xquat[:, body].copy(),
        hand_ref_quat_w=motion.body_quat_target_w[:, body - 1].copy(),  # motion arrays exclude the world body
        spring_force_w=forces.force_w.copy(),
        impedance_pos_w=forces.x_imp_w.copy(),
        heading_yaw_rad=math_np.yaw_from_quat(state.root_quat_w(env)),
        pelvis_pos_w=state.root_pos_w(env).copy(),
        pelvis_quat_w=state.root_quat_w(env).copy(),
        pelvis_height_m=state.root_pos_w(env)[:, 2].copy(),
        ref_pelvis_height_m=motion.body_pos_target_w[:, 0, 2].copy(),
        joint_pos_rad=state.joint_pos(env).copy(),
        ref_joint_pos_rad=motion.frame.joint_pos.copy(),
        kicked=np.zeros(env.num_envs, dtype=bool) if kicked is None else kicked.copy(),
        push_point_pos_w=forces.point_pos_w(env).copy(),
        qpos=env.sim.qpos.copy(),
    )


def end_reasons(env: CeerVectorEnv) -> np.ndarray:
    """(N,) why each world's episode would end at the last step: the first failure termination in
    the task's order, ``UNSTABLE``, or ``CLIP_END`` (no failure: the clip's end or still running)."""
    reason = np.full(env.num_envs, CLIP_END, dtype=object)
    for name, mask in reversed(env.terminations.masks.items()):
        if not env.terminations.terms[name].time_out:
            reason[mask] = name
    reason[env.unstable] = UNSTABLE
    return reason


def is_fall(reasons: np.ndarray) -> np.ndarray:
    """Which end reasons are falls (``FALL_TERMS`` or an unstable simulation). Shape: as ``reasons``"""
    return np.isin(np.asarray(reasons, dtype=object), (*FALL_TERMS, UNSTABLE))


def episode_ended(env: CeerVectorEnv) -> np.ndarray:
    """(N,) the world's episode ended at the last step (and the world was reset)."""
    return env.terminated | env.truncated


def clip_names(env: CeerVectorEnv) -> list[str]:
    """The names of the library's clips, in the order of their ids."""
    return list(env.components["motion"].library.names)


def play_clips(env: CeerVectorEnv, clip_ids: list[int]) -> None:
    """Play the library clips ``clip_ids`` from their start, one episode each, at the next resets
    (call ``env.reset()`` after it)."""
    env.components["motion"].set_playlist(clip_ids)


def episode_ids(env: CeerVectorEnv) -> np.ndarray:
    """(N,) the index into the playlist of each world's episode (-1: none, the playlist ran out)."""
    return env.components["motion"].episode_ids.copy()


def set_probe_force(env: CeerVectorEnv, force_w: np.ndarray | None) -> None:
    """Apply ``force_w`` (N, 3 points, 3; world frame, N) at the push points instead of the springs
    from the next step on, until it is set to None."""
    env.components["forces"].probe_force_w = None if force_w is None else np.asarray(force_w, dtype=float)


@dataclass(frozen=True)
class AdaptiveBins:
    """The motion library's sampling bins: where training starts its episodes."""

    clip_names: list[str]
    clip_of_bin: np.ndarray
    """Index into clip_names of each bin. Shape: (bins,)"""
    failure_rate: np.ndarray
    """Running failure rate of the episodes started in each bin. Shape: (bins,)"""
    start_probability: np.ndarray
    """Probability that an episode starts in each bin. Shape: (bins,)"""


def adaptive_bins(env_state: dict, motion: MotionCfg, where: str = "env_state") -> AdaptiveBins:
    """The bins kept in an env state (``CeerVectorEnv.state_dict()``, as a checkpoint keeps it)
    under the sampling settings ``motion``."""
    try:
        lib = env_state["motion"]["library"]
        names, counts = list(lib["clip_names"]), np.asarray(lib["clip_bins"], int)
        rate = np.asarray(lib["bin_failure_rate"], float)
    except (KeyError, TypeError):
        raise ValueError(f"{where}: no motion library bins (a checkpoint of a tracking run is needed)") from None
    if counts.sum() != len(rate) or len(names) != len(counts):
        raise ValueError(f"{where}: {len(names)} clips with {counts.sum()} bins but {len(rate)} failure rates")
    clip_of_bin = np.repeat(np.arange(len(names)), counts)
    shares = dict(motion.bin_group_shares or {})
    if shares and len(lib.get("clip_groups", ())) != len(names):
        raise ValueError(f"{where}: task.motion.bin_group_shares is set but the state has no clip groups")
    group_names, bin_group = bin_group_index(lib["clip_groups"], clip_of_bin) if shares else ([], None)
    p = start_probabilities(rate, motion.bin_uniform_ratio, bin_group,
                            group_share_indices(shares, group_names, field="task.motion.bin_group_shares"))
    return AdaptiveBins(names, clip_of_bin, rate, p)
