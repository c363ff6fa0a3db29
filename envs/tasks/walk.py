"""``CEER/G1Walk-v0``: walk and turn at sampled velocities, read as EE-root commands.

A from-scratch locomotion task in the student's format: the policy reads ``proprio`` (the
student's own layout, the accelerometer included) and ``command_ee``, whose root part is the arc
of the commanded velocity over the command's horizon (``ceer_envs.mdp.velocity_command``); the
critic also reads ``privileged``. Rewards in the legged-gym style: velocity and turning-rate
tracking, long alternating steps, an upright pelvis at the commanded height, the arms and waist at
the default pose, and the usual regularisers; the command's hands are drawn but not paid. Pelvis
kicks and the tracking task's domain randomisation disturb it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ceer_envs import mirror as mir
from ceer_envs.env_cfg import ActionCfg, EnvCfg, IntervalEvent
from ceer_envs.mdp import events, gait, loco_expert
from ceer_envs.mdp import locomotion as loco
from ceer_envs.mdp import observations as obs
from ceer_envs.mdp import rewards as rew
from ceer_envs.mdp import terminations as term
from ceer_envs.mdp import tracking as trk
from ceer_envs.mdp import velocity_command as vcmd
from ceer_envs.mdp.randomization import RandomizationCfg, make_randomization
from ceer_envs.tasks.common import ObservationsCfg, PushCfg, RewardWeights, proprio_components, proprio_group
from ceer_envs.terms import ObsTerm, Term, TerminationTerm, with_weights
from ceer_robots.g1 import CollisionSet, G1Options, joint_indices

UPPER_BODY_JOINTS = (
    "waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint",
    "left_shoulder_pitch_joint", "left_shoulder_roll_joint", "left_shoulder_yaw_joint", "left_elbow_joint",
    "left_wrist_roll_joint", "left_wrist_pitch_joint", "left_wrist_yaw_joint",
    "right_shoulder_pitch_joint", "right_shoulder_roll_joint", "right_shoulder_yaw_joint", "right_elbow_joint",
    "right_wrist_roll_joint", "right_wrist_pitch_joint", "right_wrist_yaw_joint",
)
HIP_SPLAY_JOINTS = ("left_hip_roll_joint", "left_hip_yaw_joint", "right_hip_roll_joint", "right_hip_yaw_joint")


@dataclass
class WalkRewardsCfg(RewardWeights):
    """Weight of each reward term (``r = sum w_k f_k dt``; 0 switches a term off)."""

    lin_vel: float = 3.0
    """Three times the legged-gym weight: at 1 (and ``yaw_rate`` 1) standing still through every
    command earned 2.9 of a perfect walk's 4.4 per second and the run stood for 2,200 iterations."""
    yaw_rate: float = 1.5
    feet_air_time: float = 1.0
    feet_flight: float = -1.0
    still_feet_air: float = -0.5
    feet_swing_height: float = -20.0
    feet_slip: float = -0.2
    lin_vel_z: float = -2.0
    ang_vel_xy: float = -0.05
    orientation: float = -2.0
    root_height: float = -10.0
    upper_body: float = -0.1
    hip_splay: float = -0.2
    stand_still: float = -0.2
    joint_vel: float = -1.0e-3
    action_rate: float = -0.01
    torque: float = -1.0e-5
    joint_limit: float = -5.0
    undesired_contacts: float = -1.0
    gait_contact: float = 0.0
    """Paid per foot whose contact matches the gait clock's schedule while the command travels
    (``task.gait``; 0 without the clock)."""
    alive: float = 2.0
    """Paid per second alive: above the regularisers' cost of a clumsy start, so that living pays."""
    termination: float = -200.0
    """Like every term, paid times the policy step (0.02 s): a fall costs 4, two seconds alive."""


@dataclass
class WalkTaskCfg:
    command: vcmd.VelocityCommandCfg = field(default_factory=vcmd.VelocityCommandCfg)
    pushes: PushCfg = field(default_factory=lambda: PushCfg(speed_m_s=0.5, interval_s=(5.0, 10.0)))
    rewards: WalkRewardsCfg = field(default_factory=WalkRewardsCfg)
    randomization: RandomizationCfg = field(default_factory=RandomizationCfg)
    observations: ObservationsCfg = field(default_factory=lambda: ObservationsCfg(imu_history=25))
    """The student's ``proprio`` (the pelvis accelerometer's last 25 readings included)."""
    gait: gait.GaitCfg = field(default_factory=gait.GaitCfg)
    """The schedule the gait rewards pay for (``ceer_envs.mdp.gait``), on the clock of
    ``observations.gait_clock_period_s``."""
    episode_length_s: float = 20.0
    loco_expert: bool = False
    """Observe the group ``loco_expert``: the input of the pretrained locomotion expert the walker
    learns from (``ceer_envs.mdp.loco_expert``), on the gait clock (``observations.gait_clock_period_s``)."""
    held_joints: tuple[str, ...] = ()
    """Joints held at the default pose whatever the policy outputs (``ActionCfg.held_joints``; e.g.
    ``UPPER_BODY_JOINTS`` for a walker that acts on its 12 leg joints). A policy trained so moves them
    when played in an env that does not hold them."""

    def __post_init__(self) -> None:
        if not self.episode_length_s > 0:
            raise ValueError(f"task.episode_length_s: {self.episode_length_s}; expected a positive length (s)")
        self.held_joints = tuple(self.held_joints)
        joint_indices(self.held_joints, "task.held_joints")
        if self.loco_expert and not self.observations.gait_clock_period_s:
            raise ValueError("task.loco_expert: true without a gait clock; the expert's phases run on it "
                             "(task.observations.gait_clock_period_s: a period in s; holosoma's expert: 1.0)")
        if self.rewards.gait_contact != 0.0 and not self.observations.gait_clock_period_s:
            raise ValueError(f"task.rewards.gait_contact: {self.rewards.gait_contact} without a gait clock; the "
                             "gait rewards follow a clock the policy must read (task.observations.gait_clock_period_s: "
                             "a period in s)")


def make_walk_cfg(cfg: WalkTaskCfg | None = None) -> EnvCfg:
    """The walking task's env config from its typed settings."""
    cfg = cfg or WalkTaskCfg()
    clock_s = cfg.observations.gait_clock_period_s
    privileged = {
        "root_lin_vel_b": ObsTerm(obs.root_lin_vel_b, mirror=mir.vectors),
        "root_height": ObsTerm(obs.root_height, mirror=mir.identity),
        "joint_vel": ObsTerm(obs.joint_vel, scale=0.05, mirror=mir.joints),
        "actuator_torque": ObsTerm(obs.actuator_torque, scale=0.02, mirror=mir.joints),
        "push_velocity": ObsTerm(obs.push_velocity_h, mirror=mir.vectors),
        "commanded_velocity": ObsTerm(vcmd.commanded_velocity, mirror=mir.planar_pose),
    }
    rewards = {
        "lin_vel": Term(loco.lin_vel_track_exp, weight=3.0, params={"sigma_m_s": 0.5}),
        "yaw_rate": Term(loco.yaw_rate_track_exp, weight=1.5, params={"sigma_rad_s": 0.5}),
        "feet_air_time": Term(loco.feet_air_time_biped, weight=1.0, params={"threshold_s": 0.4}),
        "feet_flight": Term(loco.feet_flight, weight=-1.0),
        "still_feet_air": Term(loco.still_feet_air, weight=-0.5),
        "feet_swing_height": Term(loco.feet_swing_height_l2, weight=-20.0, params={"height_m": 0.08}),
        "feet_slip": Term(trk.foot_slip_l2, weight=-0.2),
        "lin_vel_z": Term(loco.lin_vel_z_l2, weight=-2.0),
        "ang_vel_xy": Term(loco.ang_vel_xy_l2, weight=-0.05),
        "orientation": Term(loco.flat_orientation_l2, weight=-2.0),
        "root_height": Term(loco.commanded_height_l2, weight=-10.0),
        "upper_body": Term(loco.joint_deviation_l1, weight=-0.1, params={"joints": UPPER_BODY_JOINTS}),
        "hip_splay": Term(loco.joint_deviation_l1, weight=-0.2, params={"joints": HIP_SPLAY_JOINTS}),
        "stand_still": Term(loco.stand_still_l1, weight=-0.2),
        "joint_vel": Term(rew.joint_vel_l2, weight=-1e-3),
        "action_rate": Term(rew.action_rate_l2, weight=-0.01),
        "torque": Term(rew.torque_l2, weight=-1e-5),
        "joint_limit": Term(rew.joint_limit_l1, weight=-5.0),
        "undesired_contacts": Term(trk.undesired_contacts, weight=-1.0),
        "gait_contact": Term(gait.gait_contact_match, weight=0.0,
                             params={"period_s": clock_s, "stance_share": cfg.gait.stance_share}),
        "alive": Term(rew.alive, weight=2.0),
        "termination": Term(rew.terminated, weight=-200.0),
    }
    rewards = with_weights(rewards, cfg.rewards.weights(), where="task.rewards")
    terminations = {
        "time_out": TerminationTerm(term.time_out, time_out=True),
        "fell": TerminationTerm(term.root_height_below, params={"min_height_m": 0.5}),
        "tilted": TerminationTerm(term.bad_orientation, params={"max_tilt_rad": 1.0}),
    }
    metrics = {"lin_vel_error_m_s": Term(loco.lin_vel_error_m_s),
               "yaw_rate_error_rad_s": Term(loco.yaw_rate_error_rad_s)}
    components = {vcmd.VELOCITY_COMMAND: vcmd.make_velocity_command(cfg.command), loco.FEET: loco.FeetContact}
    if cfg.randomization.enabled:
        components["randomization"] = make_randomization(cfg.randomization)
    components.update(proprio_components(cfg.observations))  # last: its reset reads the state the others set
    evts = {}
    if cfg.pushes.speed_m_s > 0:
        evts[events.PUSH_EVENT] = IntervalEvent(events.push_root, cfg.pushes.interval_s,
                                                {"max_speed_xy": cfg.pushes.speed_m_s})
    observations = {"proprio": proprio_group(cfg.observations),
                    "command_ee": {"command_ee": ObsTerm(vcmd.command_ee, mirror=mir.ee_root_command)},
                    "privileged": privileged, **gait.clock_groups(clock_s)}
    if cfg.loco_expert:
        observations.update(loco_expert.expert_group(clock_s))
    return EnvCfg(
        observations=observations,
        rewards=rewards,
        terminations=terminations,
        reset=Term(events.reset_default_pose, params={"joint_pos_noise_rad": 0.1, "root_vel_noise": 0.1}),
        events=evts,
        components=components,
        metrics=metrics,
        robot=G1Options(collision=CollisionSet(body_floor=True)),
        action=ActionCfg(held_joints=cfg.held_joints),
        episode_length_s=cfg.episode_length_s,
        obs_noise=cfg.observations.noise,
    )
