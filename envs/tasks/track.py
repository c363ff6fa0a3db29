"""``CEER/G1Track-v0``: the compliant teacher's task (paper III-A/B).

Track whole-body references from the motion library while spring forces push the
hands and the torso, yielding to them as the impedance law says.
"""

from __future__ import annotations

from ceer_envs import mirror as mir
from ceer_envs.env_cfg import EnvCfg, IntervalEvent
from ceer_envs.mdp import events
from ceer_envs.mdp import observations as obs
from ceer_envs.mdp import rewards as rew
from ceer_envs.mdp import terminations as term
from ceer_envs.mdp import tracking as trk
from ceer_envs.mdp.forces import POINT_NAMES, ForceCfg, make_spring_forces
from ceer_envs.mdp.motion_reference import make_motion_reference
from ceer_envs.mdp.randomization import RandomizationCfg, make_randomization
from ceer_envs.motion.library import DEFAULT_UNIFORM_RATIO
from ceer_envs.tasks.common import proprio_group
from ceer_envs.terms import ObsTerm, Term, TerminationTerm
from ceer_robots.g1 import CollisionSet, G1Options

DEFAULT_PUSH_SPEED_M_S = 0.5
"""The default root kick: a horizontal velocity change of up to this (m/s)..."""
DEFAULT_PUSH_INTERVAL_S = (4.0, 8.0)
"""...every so many seconds, drawn uniformly (s). Evaluation's default pushes use both."""


def make_track_cfg(
    motions: list[str] | None = None,
    extra_motions: list[str] | None = None,
    split: str | None = "train",
    manifest: str | None = None,
    skip_categories: tuple[str, ...] = ("Recovery",),
    mirrored_clips: bool = False,
    forces: bool = True,
    randomize: bool = True,
    push_speed_m_s: float = DEFAULT_PUSH_SPEED_M_S,
    push_interval_s: tuple[float, float] = DEFAULT_PUSH_INTERVAL_S,
    joint_pos_history: int = 3,
    action_history: int = 2,
    episode_length_s: float = 10.0,
    terminate_on_tracking_error: bool = True,
    bin_failures: tuple[str, ...] | None = None,
    bin_uniform_ratio: float = DEFAULT_UNIFORM_RATIO,
    bin_group_shares: dict[str, float] | None = None,
    force_mode_probs: tuple[float, ...] | None = None,
    force_cfg: dict | None = None,
    force_excess_points: tuple[str, ...] | None = None,
) -> EnvCfg:
    """The tracking task. ``motions``: clip files/folders (default: the manifest's ``split``).
    ``extra_motions``: clip files/folders added to those (e.g. ``ceer-motions generate
    --stoops``'s ``$CEER_CACHE_DIR/motions/procedural_stoop``).

    ``skip_categories``: manifest categories left out of the library (default: the
    fall-and-get-up ``Recovery`` clip, which lies on the floor, which a loco-manipulation
    teacher never should).
    ``mirrored_clips``: add every clip's left-right mirror image to the library (twice the
    motion data; ``ceer_envs.motion.mirror``).
    ``terminate_on_tracking_error``: end episodes when a foot or hand strays from its target
    (training's early termination). Evaluation turns it off so that an episode ends only by a
    fall (pelvis height or tilt off the reference), the clip's end or the time limit.
    ``bin_failures``: the termination terms whose episodes count as failures for the adaptive
    sampling bins, e.g. ``("anchor_height", "anchor_orientation")`` for falls only (None: every
    failure termination; an unstable simulation always counts).
    ``bin_uniform_ratio``: the share of episodes that start in a uniformly drawn bin; the rest
    start in proportion to the bins' failure rates, so a few bins that always fail can take
    most of the rest.
    ``bin_group_shares``: fixed shares of the episode starts for some clip folders, e.g.
    ``{"omomo": 0.05}`` for the one box pick-up among 4,000 bins of procedural clips (each
    share is drawn over the folder's own bins as above; the rest over all the bins).
    ``force_mode_probs``: the probabilities of the spring-force modes none / left / right /
    both / partial per episode (None: ``ForceCfg``'s, 0.1 / 0.2 / 0.2 / 0.25 / 0.25).
    ``force_cfg``: other fields of :class:`~ceer_envs.mdp.forces.ForceCfg` that differ from
    its defaults, e.g. ``{"cap_n": (25.0, 35.0)}`` for harder springs in training (evaluation
    always uses the defaults).
    ``force_excess_points``: the push points whose spring force beyond the safety threshold the
    ``force_excess`` term penalises (None: all of ``left_hand``, ``right_hand``, ``torso``).
    Without the torso, the policy is no longer paid to follow the torso's drifting anchor with
    its whole body; ``torso_support`` (weight 0 by default) then asks the torso to yield only
    F/Kp relative to the feet.
    """
    proprio = proprio_group(joint_pos_history, action_history)
    ref_joints = {
        "ref_joint_pos": ObsTerm(trk.ref_joint_pos, mirror=mir.joints),
        "ref_joint_vel": ObsTerm(trk.ref_joint_vel, scale=0.05, mirror=mir.joints),
    }
    points = mir.point_vectors(POINT_NAMES)
    privileged = {
        "external_force": ObsTerm(trk.external_force_h, scale=1.0 / 30.0, mirror=points),
        "impedance_pos": ObsTerm(trk.impedance_pos_h, mirror=points),
        "impedance_vel": ObsTerm(trk.impedance_vel_h, scale=0.5, mirror=points),
        "ee_pos_error": ObsTerm(trk.ee_pos_error_h, mirror=points),
        "anchor_pos_error": ObsTerm(trk.anchor_pos_error_h, mirror=mir.vectors),
        "anchor_rot_error": ObsTerm(trk.anchor_rot_error, mirror=mir.pseudovectors),
        "root_lin_vel_b": ObsTerm(obs.root_lin_vel_b, mirror=mir.vectors),
        "root_height": ObsTerm(obs.root_height, mirror=mir.identity),
        "joint_vel": ObsTerm(obs.joint_vel, scale=0.05, mirror=mir.joints),
        "actuator_target": ObsTerm(obs.actuator_target, mirror=mir.joints),
        "actuator_torque": ObsTerm(obs.actuator_torque, scale=0.02, mirror=mir.joints),
    }
    command = {"command_ee": ObsTerm(trk.command_ee, mirror=mir.ee_root_command)}
    excess_points = point_indices(force_excess_points, "force_excess_points")
    rewards = {
        "ee_impedance": Term(trk.ee_impedance_exp, weight=1.0, params={"sigma_m": 0.1}),
        "force_excess": Term(trk.force_excess, weight=-0.05, params={"safe_n": 20.0, "points": excess_points}),
        "torso_support": Term(trk.torso_support_impedance_exp, weight=0.0, params={"sigma_m": 0.15}),
        "body_pos": Term(trk.body_pos_exp, weight=1.0, params={"sigma_m": 0.3}),
        "body_rot": Term(trk.body_rot_exp, weight=1.0, params={"sigma_rad": 0.4}),
        "body_lin_vel": Term(trk.body_lin_vel_exp, weight=1.0, params={"sigma": 1.0}),
        "body_ang_vel": Term(trk.body_ang_vel_exp, weight=1.0, params={"sigma": 3.14}),
        "anchor_pos": Term(trk.anchor_pos_exp, weight=0.5, params={"sigma_m": 0.3}),
        "anchor_rot": Term(trk.anchor_rot_exp, weight=0.5, params={"sigma_rad": 0.4}),
        "joint_pos": Term(trk.joint_pos_exp, weight=0.5, params={"sigma_rad": 0.8}),
        "foot_contact": Term(trk.foot_contact_match, weight=0.2),
        "foot_slip": Term(trk.foot_slip_l2, weight=-0.2),
        "action_rate": Term(rew.action_rate_l2, weight=-0.05),
        "joint_limit": Term(rew.joint_limit_l1, weight=-5.0),
        "torque": Term(rew.torque_l2, weight=-1e-5),
        "undesired_contacts": Term(trk.undesired_contacts, weight=-0.1),
        "alive": Term(rew.alive, weight=0.5),
        "termination": Term(rew.terminated, weight=-20.0),
        "fall": Term(rew.terminated_by, weight=0.0, params={"terms": ("anchor_height", "anchor_orientation")}),
    }
    terminations = {
        "time_out": TerminationTerm(term.time_out, time_out=True),
        "motion_end": TerminationTerm(trk.motion_ended, time_out=True),
        "anchor_height": TerminationTerm(trk.anchor_height_deviation, params={"max_m": 0.25}),
        "anchor_orientation": TerminationTerm(trk.anchor_orientation_deviation, params={"max_gz": 0.8}),
    }
    if terminate_on_tracking_error:
        terminations["foot_height"] = TerminationTerm(trk.foot_height_deviation, params={"max_m": 0.25})
        terminations["ee_deviation"] = TerminationTerm(trk.ee_deviation, params={"max_m": 0.4})
    if bin_failures is not None:
        allowed = [k for k, t in terminations.items() if not t.time_out]
        unknown = [k for k in bin_failures if k not in allowed]
        if unknown:
            raise ValueError(f"bin_failures: {unknown} are not failure terminations of this task; "
                             f"expected some of {allowed}")
    metrics = {name: Term(fn) for name, fn in (("ee_error_m", trk.ee_error_m), ("anchor_error_m", trk.anchor_error_m),
                                                ("joint_error_rad", trk.joint_error_rad),
                                                ("external_force_n", trk.external_force_n))}
    components = {"motion": make_motion_reference(motions=motions, extra_motions=extra_motions, split=split,
                                                  manifest=manifest,
                                                  skip_categories=tuple(skip_categories),
                                                  mirrored=mirrored_clips,
                                                  failure_terms=None if bin_failures is None else tuple(bin_failures),
                                                  uniform_ratio=bin_uniform_ratio,
                                                  group_shares=bin_group_shares)}
    if randomize:
        components["randomization"] = make_randomization(RandomizationCfg())
    components["forces"] = make_spring_forces(force_config(force_mode_probs, force_cfg), enabled=forces)
    evts = {}
    if push_speed_m_s > 0:
        evts[events.PUSH_EVENT] = IntervalEvent(events.push_root, push_interval_s, {"max_speed_xy": push_speed_m_s})
    return EnvCfg(
        observations={"proprio": proprio, "ref_joints": ref_joints, "privileged": privileged,
                      "command_ee": command},
        rewards=rewards,
        terminations=terminations,
        reset=Term(trk.reset_from_motion),
        events=evts,
        components=components,
        metrics=metrics,
        robot=G1Options(collision=CollisionSet(body_floor=True)),
        episode_length_s=episode_length_s,
        obs_noise=randomize,
    )


def point_indices(names: tuple[str, ...] | None, where: str) -> tuple[int, ...]:
    """Indices into POINT_NAMES of ``names`` (None: all of them); unknown names are an error."""
    if names is None:
        return tuple(range(len(POINT_NAMES)))
    unknown = [n for n in names if n not in POINT_NAMES]
    if unknown or not names:
        raise ValueError(f"env.task_kwargs.{where}: {list(names)}; expected a non-empty list of "
                         f"{', '.join(POINT_NAMES)}")
    return tuple(POINT_NAMES.index(n) for n in names)


def force_config(mode_probs: tuple[float, ...] | None = None, fields: dict | None = None) -> ForceCfg:
    """ForceCfg with ``mode_probs`` (None: the default) and the other ``fields`` replaced.

    Unknown field names, ``mode_probs`` among ``fields`` and values of the wrong shape are
    errors that name the field (``env.task_kwargs.force_cfg``); ForceCfg checks the values."""
    defaults = ForceCfg()
    kwargs: dict = {}
    for name, value in (fields or {}).items():
        where = f"env.task_kwargs.force_cfg.{name}"
        if name == "mode_probs":
            raise ValueError(f"{where}: set env.task_kwargs.force_mode_probs instead")
        if name not in ForceCfg.__dataclass_fields__:
            raise ValueError(f"{where}: not a field of ForceCfg; expected some of "
                             f"{sorted(set(ForceCfg.__dataclass_fields__) - {'mode_probs'})}")
        default = getattr(defaults, name)
        try:
            value = tuple(float(v) for v in value) if isinstance(default, tuple) else float(value)
        except (TypeError, ValueError):
            want = f"{len(default)} numbers" if isinstance(default, tuple) else "a number"
            raise ValueError(f"{where}: {value!r}; expected {want}") from None
        if isinstance(default, tuple) and len(value) != len(default):
            raise ValueError(f"{where}: {list(value)}; expected {len(default)} numbers")
        kwargs[name] = value
    if mode_probs is not None:
        kwargs["mode_probs"] = tuple(map(float, mode_probs))
    try:
        return ForceCfg(**kwargs)
    except ValueError as e:
        raise ValueError(f"env.task_kwargs.{e}") from None
