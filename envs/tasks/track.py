"""``CEER/G1Track-v0``: the compliant teacher's task (paper III-A/B).

Track whole-body references from the motion library while spring forces push the
hands and the torso, yielding to them as the impedance law says.
"""

from __future__ import annotations

from ceer_envs import mirror as mir
from ceer_envs.env_cfg import EnvCfg, IntervalEvent
from ceer_envs.mdp import events, gait
from ceer_envs.mdp import observations as obs
from ceer_envs.mdp import rewards as rew
from ceer_envs.mdp import terminations as term
from ceer_envs.mdp import tracking as trk
from ceer_envs.mdp.forces import POINT_NAMES, make_spring_forces
from ceer_envs.mdp.motion_reference import make_motion_reference
from ceer_envs.mdp.randomization import make_randomization
from ceer_envs.tasks.common import proprio_components, proprio_group
from ceer_envs.tasks.track_cfg import FALL_TERMS, TrackTaskCfg
from ceer_envs.terms import ObsTerm, Term, TerminationTerm, with_weights
from ceer_robots.g1 import CollisionSet, G1Options


def make_track_cfg(cfg: TrackTaskCfg | None = None) -> EnvCfg:
    """The tracking task's env config from its typed settings (default: the shipped recipe's)."""
    cfg = cfg or TrackTaskCfg()
    mo, ob, te = cfg.motion, cfg.observations, cfg.terminations
    proprio = proprio_group(ob)
    ref_joints = {
        "ref_joint_pos": ObsTerm(trk.ref_joint_pos, mirror=mir.joints),
        "ref_joint_vel": ObsTerm(trk.ref_joint_vel, scale=0.05, mirror=mir.joints),
    }
    if ob.ref_root:  # the reference root's motion, after the joints (a checkpoint without it widens)
        ref_joints["ref_root_lin_vel"] = ObsTerm(trk.ref_root_lin_vel_h, mirror=mir.vectors)
        ref_joints["ref_root_ang_vel"] = ObsTerm(trk.ref_root_ang_vel_h, mirror=mir.pseudovectors)
        ref_joints["root_target"] = ObsTerm(trk.root_target_h, mirror=mir.planar_pose)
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
    excess_points = tuple(POINT_NAMES.index(p) for p in cfg.rewards.force_excess_points)
    rewards = {
        "ee_impedance": Term(trk.ee_impedance_exp, weight=1.0, params={"sigma_m": cfg.rewards.ee_impedance_sigma_m}),
        "ee_rot": Term(trk.ee_rot_exp, weight=0.0, params={"sigma_rad": 0.5}),
        "force_excess": Term(trk.force_excess, weight=-0.05, params={"safe_n": 20.0, "points": excess_points}),
        "torso_support": Term(trk.torso_support_impedance_exp, weight=0.0, params={"sigma_m": 0.15}),
        "body_pos": Term(trk.body_pos_exp, weight=1.0, params={"sigma_m": 0.3}),
        "body_rot": Term(trk.body_rot_exp, weight=1.0, params={"sigma_rad": 0.4}),
        "body_lin_vel": Term(trk.body_lin_vel_exp, weight=1.0, params={"sigma": 1.0}),
        "body_ang_vel": Term(trk.body_ang_vel_exp, weight=1.0, params={"sigma": 3.14}),
        "root_lin_vel": Term(trk.root_lin_vel_xy_exp, weight=0.0, params={"sigma_m_s": 0.5}),
        "root_yaw_rate": Term(trk.root_yaw_rate_exp, weight=0.0, params={"sigma_rad_s": 0.7}),
        "root_pos": Term(trk.root_pos_exp, weight=0.0, params={"sigma_m": 0.5}),
        "root_yaw": Term(trk.root_yaw_exp, weight=0.0, params={"sigma_rad": 0.5}),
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
        "fall": Term(rew.terminated_by, weight=0.0, params={"terms": FALL_TERMS}),
    }
    rewards = with_weights(rewards, cfg.rewards.weights(), where="task.rewards")
    terminations = {
        "time_out": TerminationTerm(term.time_out, time_out=True),
        "motion_end": TerminationTerm(trk.motion_ended, time_out=True),
        "anchor_height": TerminationTerm(trk.anchor_height_deviation, params={"max_m": te.anchor_height_max_m}),
        "anchor_orientation": TerminationTerm(trk.anchor_orientation_deviation,
                                              params={"max_gz": te.anchor_orientation_max_gz}),
    }
    if te.tracking_error:
        terminations["foot_height"] = TerminationTerm(trk.foot_height_deviation, params={"max_m": te.foot_height_max_m})
        terminations["ee_deviation"] = TerminationTerm(trk.ee_deviation, params={"max_m": te.ee_deviation_max_m})
        if te.root_lag:
            terminations["root_lag"] = TerminationTerm(trk.root_lag, params={"max_m": te.root_lag_max_m,
                                                                            "max_rad": te.root_lag_max_rad})
    metrics = {name: Term(fn) for name, fn in (("ee_error_m", trk.ee_error_m), ("anchor_error_m", trk.anchor_error_m),
                                                ("joint_error_rad", trk.joint_error_rad),
                                                ("external_force_n", trk.external_force_n))}
    components = {"motion": make_motion_reference(mo)}
    if cfg.randomization.enabled:
        components["randomization"] = make_randomization(cfg.randomization)
    components["forces"] = make_spring_forces(cfg.forces)
    components.update(proprio_components(ob))  # last: its reset reads the state the others set
    evts = {}
    if cfg.pushes.speed_m_s > 0:
        evts[events.PUSH_EVENT] = IntervalEvent(events.push_root, cfg.pushes.interval_s,
                                                {"max_speed_xy": cfg.pushes.speed_m_s})
    return EnvCfg(
        observations={"proprio": proprio, "ref_joints": ref_joints, "privileged": privileged,
                      "command_ee": command, **gait.clock_groups(ob.gait_clock_period_s)},
        rewards=rewards,
        terminations=terminations,
        reset=Term(trk.reset_from_motion),
        events=evts,
        components=components,
        metrics=metrics,
        robot=G1Options(collision=CollisionSet(body_floor=True)),
        episode_length_s=cfg.episode_length_s,
        obs_noise=ob.noise,
    )

