"""Typed settings of ``CEER/G1Track-v0``: one nested dataclass per concern.

Every default is written once, here, and is the value the shipped teacher was last trained
with. The training entry point registers these classes as Hydra structured configs, so an
unknown field or a value of the wrong type fails when the config is composed, naming the
field; value ranges are checked when the dataclasses are built (``__post_init__``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from ceer_envs.mdp.forces import POINT_NAMES, ForceCfg
from ceer_envs.mdp.randomization import RandomizationCfg
from ceer_envs.motion.library import DEFAULT_UNIFORM_RATIO
from ceer_envs.tasks.common import ObservationsCfg, PushCfg, RewardWeights

FALL_TERMS = ("anchor_height", "anchor_orientation")
IMITATION_REWARDS = ("body_pos", "body_rot", "body_lin_vel", "body_ang_vel", "anchor_pos", "anchor_rot",
                     "joint_pos", "foot_contact", "torso_support")
"""The reward terms that imitate the reference's whole body (what ``ablation=e2e`` switches off)."""
"""The one definition of a fall: the episode ended because the pelvis height or tilt left the
reference's (or, outside any term, the simulation went unstable)."""

SHIPPED_EXTRA_MOTIONS = ("procedural_stoop", "procedural_more")
"""Clip folders outside the manifest that the teacher trains on (``make assets`` builds them)."""


@dataclass
class MotionCfg:
    """Which clips the references come from, and where episodes start in them."""

    motions: list[str] | None = None
    """Clip files or folders; None: the manifest's floor clips of ``split``."""
    extra_motions: list[str] = field(default_factory=lambda: list(SHIPPED_EXTRA_MOTIONS))
    """Files or folders added to those; a relative name missing here is taken in the library
    cache (``$CEER_CACHE_DIR/motions``)."""
    split: str | None = "train"
    manifest: str | None = None
    """Motion manifest (None: ``motion_data/manifest.yaml``)."""
    skip_categories: list[str] = field(default_factory=lambda: ["Recovery"])
    """Manifest categories left out (the fall-and-get-up clip lies on the floor)."""
    mirrored: bool = False
    """Add each clip's left-right mirror image."""
    bin_s: float = 1.0
    """Length of the adaptive sampling bins (s)."""
    bin_uniform_ratio: float = DEFAULT_UNIFORM_RATIO
    """Share of episodes started in a uniformly drawn bin; the rest follow the bins' failure rates."""
    bin_group_shares: dict[str, float] = field(default_factory=dict)
    """Fixed shares of the episode starts for clip folders, e.g. ``{omomo: 0.05}`` (on the command
    line: ``+task.motion.bin_group_shares={omomo:0.05}``, Hydra adds the keys)."""
    bin_failures: list[str] | None = field(default_factory=lambda: list(FALL_TERMS))
    """Termination terms whose episodes count as failures for the bins (None: every failure
    termination); an unstable simulation always counts."""
    root_leash_m: float = 1.0
    """The farthest the root target (the reference pelvis placed where the episode started) runs
    ahead of the robot's pelvis horizontally (m); beyond, the clip's placement is dragged along."""
    root_leash_rad: float = 0.8
    """The same for heading (rad)."""
    playback_rate: float = 1.0
    """The clips play at this fraction of their recorded speed: the reference advances by
    ``playback_rate`` times the policy step and its velocities are scaled by it, so a slowed walk
    is still a consistent one (the legs step as slowly as the root travels). Below 1: a training
    curriculum for travel; evaluation plays the clips as recorded unless asked
    (``ceer-eval tracking --playback-rate``)."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.bin_uniform_ratio <= 1.0:
            raise ValueError(f"task.motion.bin_uniform_ratio: {self.bin_uniform_ratio}; expected a share in [0, 1]")
        if not (self.root_leash_m > 0 and self.root_leash_rad > 0):
            raise ValueError(f"task.motion.root_leash_m, root_leash_rad: {self.root_leash_m}, {self.root_leash_rad}; "
                             "expected positive lengths (m, rad)")
        if not self.bin_s > 0:
            raise ValueError(f"task.motion.bin_s: {self.bin_s}; expected a positive length (s)")
        if not 0 < self.playback_rate <= 2:
            raise ValueError(f"task.motion.playback_rate: {self.playback_rate}; expected a speed factor in (0, 2]")


@dataclass
class TrackRewardsCfg(RewardWeights):
    """Weight of each reward term (``r = sum w_k f_k dt``; 0 switches a term off)."""

    ee_impedance: float = 1.0
    ee_impedance_sigma_m: float = 0.1
    """Width of ``ee_impedance``'s kernel, exp(-|x_ee - x_imp|^2 / sigma^2) (m)."""
    ee_rot: float = 0.0
    """The hands' orientation against the reference's (exp, sigma 0.5 rad)."""
    force_excess: float = -0.05
    force_excess_points: list[str] = field(default_factory=lambda: ["left_hand", "right_hand"])
    """Push points whose spring force beyond 20 N ``force_excess`` penalises."""
    torso_support: float = 4.0
    """Torso over the feet as the impedance law says (x_ref + F/Kp relative to the stance)."""
    body_pos: float = 1.0
    body_rot: float = 1.0
    body_lin_vel: float = 1.0
    body_ang_vel: float = 1.0
    root_lin_vel: float = 0.0
    """The pelvis's horizontal velocity against the reference's (exp, sigma 0.5 m/s)."""
    root_yaw_rate: float = 0.0
    """The pelvis's turning rate against the reference's (exp, sigma 0.7 rad/s)."""
    root_pos: float = 0.0
    """The pelvis's horizontal distance to the root target (exp, sigma 0.5 m): travel with the clip."""
    root_yaw: float = 0.0
    """The pelvis's heading against the root target's (exp, sigma 0.5 rad): turn with the clip."""
    anchor_pos: float = 0.5
    anchor_rot: float = 0.5
    joint_pos: float = 0.5
    foot_contact: float = 0.2
    foot_slip: float = -0.2
    action_rate: float = -0.05
    joint_limit: float = -5.0
    torque: float = -1.0e-5
    undesired_contacts: float = -0.1
    alive: float = 0.5
    termination: float = -20.0
    fall: float = -500.0
    """Extra penalty when an episode ends by a fall, on top of ``termination``."""

    PARAMETERS: ClassVar[tuple[str, ...]] = ("ee_impedance_sigma_m",)

    def __post_init__(self) -> None:
        if not self.ee_impedance_sigma_m > 0:
            raise ValueError(f"task.rewards.ee_impedance_sigma_m: {self.ee_impedance_sigma_m}; expected a positive "
                             "kernel width (m)")
        unknown = [p for p in self.force_excess_points if p not in POINT_NAMES]
        if unknown or not self.force_excess_points:
            raise ValueError(f"task.rewards.force_excess_points: {list(self.force_excess_points)}; expected a "
                             f"non-empty list of {', '.join(POINT_NAMES)}")


@dataclass
class TrackTerminationsCfg:
    """When an episode ends early. The pelvis terms define a fall (``FALL_TERMS``)."""

    anchor_height_max_m: float = 0.25
    anchor_orientation_max_gz: float = 0.8
    """Largest difference of the projected gravity's z between the robot's and the reference's pelvis."""
    tracking_error: bool = True
    """Also end when a foot or hand strays (training's early termination; evaluation turns it off)."""
    foot_height_max_m: float = 0.25
    ee_deviation_max_m: float = 0.4
    root_lag: bool = False
    """With ``tracking_error``: also end when the pelvis lags the root target (``task.motion``'s,
    the clip placed where the episode started) by more than ``root_lag_max_m`` or ``root_lag_max_rad``,
    so that a policy that does not travel and turn with its clips loses the rest of the episode."""
    root_lag_max_m: float = 0.5
    root_lag_max_rad: float = 0.6


@dataclass
class TrackObservationsCfg(ObservationsCfg):
    ref_root: bool = False
    """Add the reference pelvis's linear and angular velocity (heading frame) and the root target
    relative to the pelvis (x, y in the heading frame, yaw) to ``ref_joints``."""


@dataclass
class TrackTaskCfg:
    """Everything that defines the tracking task."""

    motion: MotionCfg = field(default_factory=MotionCfg)
    forces: ForceCfg = field(default_factory=ForceCfg)
    pushes: PushCfg = field(default_factory=PushCfg)
    rewards: TrackRewardsCfg = field(default_factory=TrackRewardsCfg)
    terminations: TrackTerminationsCfg = field(default_factory=TrackTerminationsCfg)
    randomization: RandomizationCfg = field(default_factory=RandomizationCfg)
    observations: TrackObservationsCfg = field(default_factory=TrackObservationsCfg)
    episode_length_s: float = 10.0

    def __post_init__(self) -> None:
        if not self.episode_length_s > 0:
            raise ValueError(f"task.episode_length_s: {self.episode_length_s}; expected a positive length (s)")
        failures = self.motion.bin_failures
        if failures is not None:
            te = self.terminations
            allowed = [*FALL_TERMS, *(("foot_height", "ee_deviation") if te.tracking_error else ()),
                       *(("root_lag",) if te.tracking_error and te.root_lag else ())]
            unknown = [k for k in failures if k not in allowed]
            if unknown:
                raise ValueError(f"task.motion.bin_failures: {unknown} are not failure terminations of this task; "
                                 f"expected some of {allowed}")
