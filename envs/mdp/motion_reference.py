"""The motion reference of every world: which clip, at what time, and its targets.

Each episode starts at a (clip, time) drawn from the library's failure-weighted bins
(reference-state initialisation) and plays the clip forward at the policy rate. The
reference is *anchored* to the robot as in BeyondMimic: body targets keep the
reference's height and shape but are moved so that the reference pelvis (the anchor)
sits at the robot pelvis's x, y and heading. The per-step results are attributes:

* ``frame``: the raw reference (:class:`~ceer_envs.motion.library.MotionFrame`);
* ``body_pos_target_w`` (N, B, 3), ``body_quat_target_w`` (N, B, 4),
  ``body_lin_vel_target_w``, ``body_ang_vel_target_w``: the anchored body targets.

The anchored targets say how the body should be shaped, not where it should go. Where the
pelvis should go is the *root target*: the reference pelvis's planar pose (x, y, yaw) placed
in the world where the episode started (the robot starts on the reference), so it travels
and turns as the clip does. It is held on a leash: when the robot lags more than
``leash_m`` (horizontally) or ``leash_rad`` (heading) behind it, the clip's placement moves
so that it is that far ahead and no farther. ``root_target_pos_w`` (N, 3; z: the reference
height) and ``root_target_yaw`` (N,) hold it; :meth:`future_root_target` looks ahead.

``playback_rate`` below 1 plays every clip slowed down: ``times_s`` (clip time) advances by that
fraction of each step and the reference's velocities are scaled by it (:func:`slowed_frame`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ceer_envs import math_np
from ceer_envs.env_cfg import Component
from ceer_envs.motion.library import DEFAULT_UNIFORM_RATIO, MotionFrame, MotionLibrary
from ceer_envs.motion.manifest import clip_paths, read_manifest
from ceer_envs.motion.sources import library_dir

if TYPE_CHECKING:
    from ceer_envs.tasks.track_cfg import MotionCfg
    from ceer_envs.vector_env import CeerVectorEnv


def default_manifest() -> Path:
    """motion_data/manifest.yaml of the checkout, or the copy installed as package data."""
    repo = Path(__file__).resolve().parents[2] / "motion_data" / "manifest.yaml"
    if repo.exists():
        return repo
    from importlib import resources

    return Path(str(resources.files("ceer_motion_data") / "manifest.yaml"))


def load_library(motions: list[str] | None, split: str | None, manifest: str | None,
                 bin_s: float, skip_categories: tuple[str, ...] = (), mirrored: bool = False,
                 uniform_ratio: float = DEFAULT_UNIFORM_RATIO,
                 extra_motions: list[str] | None = None,
                 group_shares: dict[str, float] | None = None) -> MotionLibrary:
    """``motions``: explicit files/folders; else the manifest's floor clips of ``split`` in the
    library cache, less those of ``skip_categories``; ``mirrored``: with their mirror images.
    ``uniform_ratio``: the share of episodes that start in a uniformly drawn bin (the rest
    in proportion to the bins' failure rates). ``extra_motions``: files/folders added to
    either (e.g. ``ceer-motions generate --stoops``'s folder, which no manifest lists); a
    relative path that does not exist is taken in the library cache (``procedural_stoop``).
    ``group_shares``: fixed shares of the episode starts for clip folders (``{"omomo": 0.05}``)."""
    extra = [_existing_path(m, "task.motion.extra_motions") for m in extra_motions or ()]
    if motions:
        return MotionLibrary.from_paths([Path(m).expanduser() for m in motions] + extra, mirrored=mirrored,
                                        bin_s=bin_s, uniform_ratio=uniform_ratio, group_shares=group_shares)
    path = Path(manifest) if manifest else default_manifest()
    if not path.exists():
        raise FileNotFoundError(f"{path}: no motion manifest; pass motions=[...] or run `ceer-motions manifest`")
    files = clip_paths(read_manifest(path), split=split, skip_categories=tuple(skip_categories))
    missing = [f for f in files if not f.exists()]
    if missing:
        raise FileNotFoundError(f"{len(missing)} clips of {path} are not in {library_dir()} (first: {missing[0]}); "
                                "run `ceer-motions fetch` and `ceer-motions generate --minutes 30`")
    return MotionLibrary.from_paths(files + extra, mirrored=mirrored, bin_s=bin_s, uniform_ratio=uniform_ratio,
                                    group_shares=group_shares)


def _existing_path(name: str, field: str) -> Path:
    path = Path(name).expanduser()
    if not path.exists() and not path.is_absolute() and (library_dir() / path).exists():
        path = library_dir() / path
    if not path.exists():
        raise FileNotFoundError(f"{field}: {name} is neither a path nor in the library {library_dir()} "
                                "(expected .npz clips or folders of them; `ceer-motions generate --stoops "
                                "--minutes 12 --seed 1` makes procedural_stoop, `ceer-motions generate "
                                "--folder NAME` makes NAME)")
    return path


class MotionReference(Component):
    def __init__(self, env: CeerVectorEnv, motions: list[str] | None = None, split: str | None = "train",
                 manifest: str | None = None, bin_s: float = 1.0, skip_categories: tuple[str, ...] = (),
                 mirrored: bool = False, failure_terms: tuple[str, ...] | None = None,
                 uniform_ratio: float = DEFAULT_UNIFORM_RATIO, extra_motions: list[str] | None = None,
                 group_shares: dict[str, float] | None = None, leash_m: float = 1.0,
                 leash_rad: float = 0.8, playback_rate: float = 1.0) -> None:
        """``failure_terms``: the termination terms that count as an episode's failure for the
        adaptive bins (None: any failure termination); ``uniform_ratio``: the share of episodes
        started in a uniformly drawn bin; ``group_shares``: fixed shares of them for some clip
        folders; ``leash_m``, ``leash_rad``: the longest lag of the robot's pelvis behind the root
        target (m, rad); ``playback_rate``: clip time per unit of simulated time (1: as recorded)."""
        if not (leash_m > 0 and leash_rad > 0):
            raise ValueError(f"task.motion.root_leash_m, root_leash_rad: {leash_m}, {leash_rad}; expected "
                             "positive lengths (m, rad)")
        self.leash_m, self.leash_rad = float(leash_m), float(leash_rad)
        if not 0 < playback_rate <= 2:
            raise ValueError(f"task.motion.playback_rate: {playback_rate}; expected a speed factor in (0, 2]")
        self.playback_rate = float(playback_rate)
        self.library = load_library(motions, split, manifest, bin_s, skip_categories, mirrored, uniform_ratio,
                                    extra_motions, group_shares)
        self.failure_terms = failure_terms
        lib_bodies = self.library.body_names
        model_bodies = tuple(env.model.body(i).name for i in range(1, env.model.nbody))
        if lib_bodies != model_bodies:
            raise ValueError(f"motion bodies {lib_bodies[:3]}... differ from the model's {model_bodies[:3]}...")
        n = env.num_envs
        self.playlist: list[int] | None = None
        """Evaluation: clips to play from their start, in order (None: failure-weighted sampling)."""
        self._next_episode = 0
        self.episode_ids = np.full(n, -1, dtype=np.int64)
        """Index into the playlist of each world's episode (-1: none, or the playlist ran out)."""
        self.clip_ids = np.zeros(n, dtype=np.int64)
        self.times_s = np.zeros(n)
        self.start_times_s = np.zeros(n)
        self.placement = np.zeros((n, 3))
        """Each world's placement of its clip: (x, y, yaw) of the planar motion taking the clip's
        frame to the world's for the root target (zero at an episode's start)."""
        self._refresh(env)

    # -- checkpoint state: the adaptive bins
    def state_dict(self) -> dict:
        return {"library": self.library.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        if "library" in state:
            self.library.load_state_dict(state["library"])

    # -- sampling and state
    def set_playlist(self, clip_ids: list[int]) -> None:
        """Play ``clip_ids`` from time 0, one episode each, in world order at every reset."""
        self.playlist = [int(c) for c in clip_ids]
        self._next_episode = 0

    def sample(self, env: CeerVectorEnv, ids: np.ndarray) -> None:
        """New (clip, time) for worlds ``ids``; first, feed their finished episodes to the bins."""
        finished = ids[env.episode_length[ids] > 0]
        if len(finished) and self.playlist is None:
            self.library.update_failures(self.clip_ids[finished], self.start_times_s[finished],
                                         self._failed(env, finished))
        if self.playlist is not None:
            k = np.arange(self._next_episode, self._next_episode + len(ids))
            self._next_episode += len(ids)
            valid = k < len(self.playlist)
            self.episode_ids[ids] = np.where(valid, k, -1)
            clips = np.array([self.playlist[i] if v else 0 for i, v in zip(k, valid, strict=True)], dtype=np.int64)
            times = np.zeros(len(ids))
        else:
            clips, times = self.library.sample(len(ids), env.rng)
        self.clip_ids[ids] = clips
        self.times_s[ids] = times
        self.start_times_s[ids] = times
        self.placement[ids] = 0.0

    def _failed(self, env: CeerVectorEnv, ids: np.ndarray) -> np.ndarray:
        if self.failure_terms is None:
            return env.terminated[ids]
        failed = env.unstable[ids].copy()
        for name in self.failure_terms:
            failed |= env.terminations.masks[name][ids]
        return failed

    def reference_state(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Robot qpos (n, 36) and qvel (n, 35) of the raw reference of worlds ``ids``."""
        fr = self._frame(ids)
        qpos = np.concatenate((fr.body_pos_w[:, 0], fr.body_quat_w[:, 0], fr.joint_pos), axis=1)
        ang_b = math_np.quat_rotate_inverse(fr.body_quat_w[:, 0], fr.body_ang_vel_w[:, 0])
        qvel = np.concatenate((fr.body_lin_vel_w[:, 0], ang_b, fr.joint_vel), axis=1)
        return qpos, qvel

    def reset(self, env: CeerVectorEnv, ids: np.ndarray) -> None:
        self._refresh(env, ids)  # the other worlds were refreshed by post_physics

    def post_physics(self, env: CeerVectorEnv) -> None:
        self.times_s += self.playback_rate * env.step_dt
        self._refresh(env)

    def ended(self) -> np.ndarray:
        return self.library.ended(self.clip_ids, self.times_s)

    def future_root_target(self, horizon_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The root target ``horizon_s`` of simulated time ahead (clamped at each clip's end) in the
        world, as the clip is placed now: position (N, 3; z the reference's) and yaw (N,)."""
        pos, quat = self.library.root_at(self.clip_ids, self.times_s + self.playback_rate * horizon_s)
        return place_planar(self.placement, pos, math_np.yaw_from_quat(quat))

    def log(self, env: CeerVectorEnv) -> dict[str, float]:
        """Training: the adaptive bins' failure rate per clip folder (motion source)."""
        if self.playlist is not None:
            return {}
        return {f"Motion/failure_rate/{g or 'clips'}": v for g, v in self.library.failure_rate_by_group().items()}

    # -- targets
    def _refresh(self, env: CeerVectorEnv, ids: np.ndarray | None = None) -> None:
        """Reference frame and anchored targets of every world, or of worlds ``ids`` only."""
        if ids is None:
            self.frame = self._frame()
            self.placement = leashed_placement(self.placement, self.frame.body_pos_w[:, 0],
                                               math_np.yaw_from_quat(self.frame.body_quat_w[:, 0]),
                                               env.sim.qpos[:, 0:2], math_np.yaw_from_quat(env.sim.qpos[:, 3:7]),
                                               self.leash_m, self.leash_rad)
            self.root_target_pos_w, self.root_target_yaw = place_planar(
                self.placement, self.frame.body_pos_w[:, 0], math_np.yaw_from_quat(self.frame.body_quat_w[:, 0]))
            (self.body_pos_target_w, self.body_quat_target_w,
             self.body_lin_vel_target_w, self.body_ang_vel_target_w) = anchored_targets(*self._anchor(env), self.frame)
            return
        fr = self._frame(ids)
        for f in dataclasses.fields(fr):
            getattr(self.frame, f.name)[ids] = getattr(fr, f.name)
        pos, yaw = place_planar(self.placement[ids], fr.body_pos_w[:, 0], math_np.yaw_from_quat(fr.body_quat_w[:, 0]))
        self.root_target_pos_w[ids], self.root_target_yaw[ids] = pos, yaw
        for full, part in zip((self.body_pos_target_w, self.body_quat_target_w, self.body_lin_vel_target_w,
                               self.body_ang_vel_target_w), anchored_targets(*self._anchor(env, ids), fr), strict=True):
            full[ids] = part

    def _anchor(self, env: CeerVectorEnv, ids: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Where the body targets are anchored, (x, y) and yaw of every world or of worlds ``ids``:
        the robot's pelvis."""
        qpos = env.sim.qpos[slice(None) if ids is None else ids]
        return qpos[:, 0:2], math_np.yaw_from_quat(qpos[:, 3:7])

    def _frame(self, ids: np.ndarray | None = None) -> MotionFrame:
        """The reference of every world, or of worlds ``ids``, at its clip time, slowed by the rate."""
        if ids is None:
            return slowed_frame(self.library.frame(self.clip_ids, self.times_s), self.playback_rate)
        return slowed_frame(self.library.frame(self.clip_ids[ids], self.times_s[ids]), self.playback_rate)


def slowed_frame(fr: MotionFrame, rate: float) -> MotionFrame:
    """``fr`` as the clip played at ``rate`` times its speed: the same poses, every velocity
    (joints', bodies' linear and angular) times ``rate``. Rate 1 returns ``fr`` itself."""
    if rate == 1.0:
        return fr
    return dataclasses.replace(fr, joint_vel=fr.joint_vel * rate, body_lin_vel_w=fr.body_lin_vel_w * rate,
                               body_ang_vel_w=fr.body_ang_vel_w * rate)


def anchored_targets(anchor_xy: np.ndarray, anchor_yaw: np.ndarray, fr: MotionFrame) -> tuple[np.ndarray, ...]:
    """Reference bodies moved so that the reference pelvis sits at ``anchor_xy`` (n, 2) with
    heading ``anchor_yaw`` (n,), the robot's pelvis or the root target (height and tilt stay the
    reference's): positions, quaternions, linear and angular velocities in the world frame."""
    ref_anchor = fr.body_pos_w[:, 0]
    dyaw = math_np.quat_from_yaw(anchor_yaw - math_np.yaw_from_quat(fr.body_quat_w[:, 0]))  # (n, 4)
    rel = fr.body_pos_w - ref_anchor[:, None, :]
    dq = np.repeat(dyaw[:, None, :], rel.shape[1], axis=1)
    pos = math_np.quat_rotate(dq, rel)
    pos[..., 0:2] += anchor_xy[:, None, :]
    pos[..., 2] += ref_anchor[:, None, 2]
    return (pos, math_np.quat_mul(dq, fr.body_quat_w), math_np.quat_rotate(dq, fr.body_lin_vel_w),
            math_np.quat_rotate(dq, fr.body_ang_vel_w))

def place_planar(placement: np.ndarray, pos: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clip-frame pelvis poses (pos (n, 3), yaw (n,)) moved by ``placement`` (n, 3: x, y, yaw of a
    planar motion): the rotation about the world's z, then the shift. Height is kept."""
    c, s = np.cos(placement[:, 2]), np.sin(placement[:, 2])
    out = pos.copy()
    out[:, 0] = c * pos[:, 0] - s * pos[:, 1] + placement[:, 0]
    out[:, 1] = s * pos[:, 0] + c * pos[:, 1] + placement[:, 1]
    return out, math_np.wrap_angle(yaw + placement[:, 2])


def leashed_placement(placement: np.ndarray, ref_pos: np.ndarray, ref_yaw: np.ndarray, robot_xy: np.ndarray,
                      robot_yaw: np.ndarray, leash_m: float | np.ndarray,
                      leash_rad: float | np.ndarray) -> np.ndarray:
    """``placement`` changed as little as keeps the placed reference pelvis within ``leash_m``
    of the robot's pelvis horizontally and ``leash_rad`` of its heading: the heading is turned
    about the placed pelvis (which stays put), then the position is pulled along the line to it.
    The leashes are one for all worlds or one per world ((n,) each); zero places the reference
    pelvis on the robot's."""
    out = placement.copy()
    pos, yaw = place_planar(out, ref_pos, ref_yaw)
    yaw_lag = math_np.wrap_angle(yaw - robot_yaw)
    turn = np.sign(yaw_lag) * np.maximum(np.abs(yaw_lag) - leash_rad, 0.0)
    if np.any(turn):
        c, s = np.cos(-turn), np.sin(-turn)
        px, py = out[:, 0] - pos[:, 0], out[:, 1] - pos[:, 1]  # the placement's origin, about the pelvis
        out[:, 0] = pos[:, 0] + c * px - s * py
        out[:, 1] = pos[:, 1] + s * px + c * py
        out[:, 2] = math_np.wrap_angle(out[:, 2] - turn)
    lag = pos[:, 0:2] - robot_xy
    dist = np.linalg.norm(lag, axis=1)
    pull = np.maximum(dist - leash_m, 0.0) / np.maximum(dist, 1e-9)
    out[:, 0:2] -= lag * pull[:, None]
    return out


def make_motion_reference(cfg: MotionCfg):
    """Component factory for EnvCfg.components: ``f(env)``, from the task's motion settings."""
    return lambda env: MotionReference(
        env, motions=cfg.motions, split=cfg.split, manifest=cfg.manifest, bin_s=cfg.bin_s,
        skip_categories=tuple(cfg.skip_categories), mirrored=cfg.mirrored,
        failure_terms=None if cfg.bin_failures is None else tuple(cfg.bin_failures),
        uniform_ratio=cfg.bin_uniform_ratio, extra_motions=cfg.extra_motions,
        group_shares=dict(cfg.bin_group_shares) or None, leash_m=cfg.root_leash_m, leash_rad=cfg.root_leash_rad,
        playback_rate=cfg.playback_rate)
