"""``CEER/G1Stand-v0``: hold the default pose under random pushes."""

from __future__ import annotations

from dataclasses import dataclass, field

from ceer_envs import mirror as mir
from ceer_envs.env_cfg import EnvCfg, IntervalEvent
from ceer_envs.mdp import events, gait
from ceer_envs.mdp import observations as obs
from ceer_envs.mdp import rewards as rew
from ceer_envs.mdp import terminations as term
from ceer_envs.tasks.common import ObservationsCfg, PushCfg, RewardWeights, proprio_components, proprio_group
from ceer_envs.terms import ObsTerm, Term, TerminationTerm, with_weights

STAND_ROOT_HEIGHT_M = 0.75


@dataclass
class StandRewardsCfg(RewardWeights):
    """Weight of each reward term (``r = sum w_k f_k dt``; 0 switches a term off)."""

    alive: float = 2.0
    upright: float = 1.0
    root_height: float = 1.0
    default_pose: float = 0.5
    root_lin_vel_xy: float = -0.2
    root_ang_vel: float = -0.05
    joint_vel: float = -1.0e-3
    action_rate: float = -0.01
    torque: float = -1.0e-5
    joint_limit: float = -1.0
    termination: float = -50.0


@dataclass
class StandTaskCfg:
    pushes: PushCfg = field(default_factory=lambda: PushCfg(interval_s=(3.0, 6.0)))
    rewards: StandRewardsCfg = field(default_factory=StandRewardsCfg)
    observations: ObservationsCfg = field(default_factory=ObservationsCfg)
    episode_length_s: float = 20.0


def make_stand_cfg(cfg: StandTaskCfg | None = None) -> EnvCfg:
    """The standing task: hold the default pose while kicks push the pelvis in x and y."""
    cfg = cfg or StandTaskCfg()
    proprio = proprio_group(cfg.observations)
    privileged = {
        "root_lin_vel_b": ObsTerm(obs.root_lin_vel_b, mirror=mir.vectors),
        "root_height": ObsTerm(obs.root_height, mirror=mir.identity),
        "joint_vel": ObsTerm(obs.joint_vel, scale=0.05, mirror=mir.joints),
        "actuator_torque": ObsTerm(obs.actuator_torque, scale=0.02, mirror=mir.joints),
        "push_velocity": ObsTerm(obs.push_velocity_h, mirror=mir.vectors),
    }
    rewards = {
        "alive": Term(rew.alive, weight=2.0),
        "upright": Term(rew.upright_exp, weight=1.0, params={"sigma": 0.3}),
        "root_height": Term(rew.root_height_exp, weight=1.0, params={"target_m": STAND_ROOT_HEIGHT_M, "sigma": 0.1}),
        "default_pose": Term(rew.default_pose_exp, weight=0.5, params={"sigma": 0.6}),
        "root_lin_vel_xy": Term(rew.root_lin_vel_xy_l2, weight=-0.2),
        "root_ang_vel": Term(rew.root_ang_vel_l2, weight=-0.05),
        "joint_vel": Term(rew.joint_vel_l2, weight=-1e-3),
        "action_rate": Term(rew.action_rate_l2, weight=-0.01),
        "torque": Term(rew.torque_l2, weight=-1e-5),
        "joint_limit": Term(rew.joint_limit_l1, weight=-1.0),
        "termination": Term(rew.terminated, weight=-50.0),
    }
    rewards = with_weights(rewards, cfg.rewards.weights(), where="task.rewards")
    terminations = {
        "time_out": TerminationTerm(term.time_out, time_out=True),
        "fell": TerminationTerm(term.root_height_below, params={"min_height_m": 0.45}),
        "tilted": TerminationTerm(term.bad_orientation, params={"max_tilt_rad": 1.0}),
    }
    return EnvCfg(
        observations={"proprio": proprio, "privileged": privileged,
                      **gait.clock_groups(cfg.observations.gait_clock_period_s)},
        rewards=rewards,
        terminations=terminations,
        reset=Term(events.reset_default_pose, params={"joint_pos_noise_rad": 0.1, "root_vel_noise": 0.1}),
        events={events.PUSH_EVENT: IntervalEvent(events.push_root, cfg.pushes.interval_s,
                                                 {"max_speed_xy": cfg.pushes.speed_m_s})},
        components=proprio_components(cfg.observations),
        episode_length_s=cfg.episode_length_s,
        obs_noise=cfg.observations.noise,
    )
