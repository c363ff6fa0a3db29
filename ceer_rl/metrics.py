"""Tracking metrics (the paper's Table I definitions, used everywhere), from per-episode traces.

Per episode, per frame (50 Hz) and hand: EE position error |x_ee - x_target| (m); EE
orientation error, the geodesic angle between the hand's and the reference hand's
orientation (rad); EE jerk, the norm of the third finite difference of the hand
position, (x[t+3] - 3 x[t+2] + 3 x[t+1] - x[t]) / dt^3 (m/s^3). Aggregates pool every
frame of every episode: RMSE and std of the position error, mean and std of the
orientation error, RMS of the jerk. Fall rate: the fraction of episodes that ended by
a failure termination (a fall). EE lost rate: the fraction of episodes in which a hand was
ever farther than ``EE_LOST_M`` from its target. ``ends``: episodes per end reason.
``fall_times_s``: when each fall happened (s after the episode's start, in order of the
episodes); ``falls_per_min``: falls per minute of evaluated motion (clips differ in length,
and so does an episode's chance to fall); ``fall_rate_ci95``: the Wilson score interval of the
fall rate at 95% (with 45 episodes, 4 falls give 0.035-0.21: checkpoints this close need
hundreds of episodes to rank). ``fall_causes``: the falls counted by what pushed the robot in
the ``FALL_WINDOW_S`` before it (:func:`fall_context`): a spring force of at least
``SPRING_CAUSE_N`` (horizontal) at some push point, a pelvis kick, both, or neither.
``falls_pelvis``: the falls counted by where the pelvis was against the reference's height just
before (``below_reference``: it sank; ``above_reference``: it did not follow the reference down).
Root tracking: at every frame k at least one command horizon H (1 s, ``ROOT_HORIZON_S``) into an
episode, the pelvis's horizontal displacement over the last H in the heading frame of frame k - H,
against the root part of the command of frame k - H (which asked for that motion);
``root_disp_err_m`` is the RMS of the norm of that difference, ``root_yaw_err_rad`` the RMS of the
yaw change's error (both pooled over the frames that have a full horizon, ``root_frames``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ceer_envs.command import horizon_frames, root_motion_h
from ceer_envs.mdp.forces import POINT_NAMES  # the push points, in the order of EpisodeTrace.force_xy_n

EE_LOST_M = 0.4
FALL_WINDOW_S = 1.5
"""How far back before a fall :func:`fall_context` looks for the disturbances (s)."""
SPRING_CAUSE_N = 10.0
"""A spring counts as a fall's disturbance from this horizontal force on (N)."""
FALL_CAUSES = ("spring", "kick", "spring+kick", "neither")
Z_95 = 1.959964  # two-sided 95% quantile of the standard normal


def wilson_interval(k: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a proportion: ``k`` successes in ``n`` trials."""
    if n <= 0:
        raise ValueError(f"wilson_interval: n={n}, expected at least one trial")
    p, z2 = k / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * np.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


@dataclass
class EpisodeTrace:
    clip: str
    dt: float
    ee_pos_err_m: list = field(default_factory=list)  # per frame: (2,)
    ee_rot_err_rad: list = field(default_factory=list)  # per frame: (2,)
    ee_pos_w: list = field(default_factory=list)  # per frame: (2, 3)
    joint_err_rad: list = field(default_factory=list)  # per frame: (29,)
    force_xy_n: list = field(default_factory=list)  # per frame: (3,) horizontal spring force per push point (N)
    kick_frames: list = field(default_factory=list)  # frame indices at which the pelvis was kicked
    pelvis_height_off_m: list = field(default_factory=list)  # per frame: pelvis height minus the reference's (m)
    root_pos_w: list = field(default_factory=list)  # per frame: (3,) pelvis position
    root_quat_w: list = field(default_factory=list)  # per frame: (4,) pelvis orientation
    root_command: list = field(default_factory=list)  # per frame: (3,) the command's root_x, root_y, root_yaw
    fell: bool = False
    end: str = "clip_end"  # what ended the episode: clip_end or the failure termination's name

    def record_frame(self, hand_pos_w: np.ndarray, hand_pos_err_m: np.ndarray, hand_rot_err_rad: np.ndarray,
                     joint_err_rad: np.ndarray, pelvis_height_off_m: float, root_pos_w: np.ndarray,
                     root_quat_w: np.ndarray, root_command: np.ndarray, spring_force_w: np.ndarray,
                     kicked: bool) -> None:
        """Append one policy step: the hands (2, 3) and their errors (2,), (2,); the joints' error
        against the reference (29,); the pelvis's height off the reference's (m), its position (3,)
        and orientation (4,); the command's root part (3,); the spring forces at the push points
        (3, 3), world frame (N); whether the pelvis was kicked at this step."""
        if kicked:
            self.kick_frames.append(len(self.ee_pos_err_m))
        self.force_xy_n.append(np.linalg.norm(np.asarray(spring_force_w)[:, :2], axis=-1))
        self.ee_pos_w.append(np.array(hand_pos_w, dtype=float))
        self.ee_pos_err_m.append(np.array(hand_pos_err_m, dtype=float))
        self.ee_rot_err_rad.append(np.array(hand_rot_err_rad, dtype=float))
        self.joint_err_rad.append(np.array(joint_err_rad, dtype=float))
        self.pelvis_height_off_m.append(float(pelvis_height_off_m))
        self.root_pos_w.append(np.array(root_pos_w, dtype=float))
        self.root_quat_w.append(np.array(root_quat_w, dtype=float))
        self.root_command.append(np.array(root_command, dtype=float))

    def root_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Per frame with a full horizon: the norm of the displacement error (m) and the yaw
        error (rad) of the pelvis against the root command of one horizon before. Shapes (F,), (F,)"""
        h = horizon_frames(1.0 / self.dt)
        n = len(self.root_command)
        if n <= h:
            return np.zeros(0), np.zeros(0)
        pos, quat = np.asarray(self.root_pos_w), np.asarray(self.root_quat_w)
        achieved = root_motion_h(pos[:-h], quat[:-h], pos[h:], quat[h:])
        err = achieved - np.asarray(self.root_command)[:-h]
        return np.linalg.norm(err[:, 0:2], axis=-1), np.abs(np.arctan2(np.sin(err[:, 2]), np.cos(err[:, 2])))

    def jerk(self) -> np.ndarray:
        """Norm of the EE jerk per frame and hand (m/s^3). Shape: (T - 3, 2)"""
        x = np.asarray(self.ee_pos_w)
        if len(x) < 4:
            return np.zeros((0, 2))
        j = (x[3:] - 3 * x[2:-1] + 3 * x[1:-2] - x[:-3]) / self.dt**3
        return np.linalg.norm(j, axis=-1)


def fall_context(trace: EpisodeTrace) -> dict:
    """What pushed the robot in the ``FALL_WINDOW_S`` before the end of ``trace`` (a fall):
    ``time_s`` (as in ``fall_times_s``), ``peak_spring_n`` (the largest horizontal spring force
    per push point in the window), ``since_kick_s`` (the last kick in the window, s before the
    fall; None without one), ``cause`` (one of FALL_CAUSES) and ``pelvis_height_off_m`` (the pelvis
    height minus the reference's at the last frame before the fall; negative: it sank below the
    reference, positive: it stayed above a reference that went down; None when not traced)."""
    n = len(trace.ee_pos_err_m)
    lo = max(0, n - int(round(FALL_WINDOW_S / trace.dt)))
    window = np.asarray(trace.force_xy_n[lo:n], dtype=float).reshape(-1, len(POINT_NAMES))
    peak = window.max(axis=0) if len(window) else np.zeros(len(POINT_NAMES))
    kicks = [k for k in trace.kick_frames if lo <= k < n]
    since_kick = round((n - kicks[-1]) * trace.dt, 2) if kicks else None
    spring = bool(peak.max() >= SPRING_CAUSE_N)
    cause = {(True, True): "spring+kick", (True, False): "spring", (False, True): "kick",
             (False, False): "neither"}[(spring, since_kick is not None)]
    off = round(float(trace.pelvis_height_off_m[-1]), 3) if trace.pelvis_height_off_m else None
    return {"time_s": round(n * trace.dt, 2), "peak_spring_n": dict(zip(POINT_NAMES, np.round(peak, 1).tolist(),
                                                                          strict=True)),
            "since_kick_s": since_kick, "cause": cause,
            "pelvis_height_off_m": off}


def summarize(traces: list[EpisodeTrace]) -> dict:
    """Pooled metrics of ``traces`` (see module docstring)."""
    if not traces:
        raise ValueError("no episodes to summarize")
    pos = np.concatenate([np.asarray(t.ee_pos_err_m).reshape(-1) for t in traces])
    rot = np.concatenate([np.asarray(t.ee_rot_err_rad).reshape(-1) for t in traces])
    jerk = np.concatenate([t.jerk().reshape(-1) for t in traces])
    joints = np.concatenate([np.asarray(t.joint_err_rad).reshape(-1) for t in traces])
    root = [t.root_errors() for t in traces]
    root_disp = np.concatenate([r[0] for r in root])
    root_yaw = np.concatenate([r[1] for r in root])
    falls = [fall_context(t) for t in traces if t.fell]
    pelvis_offs = [f["pelvis_height_off_m"] for f in falls if f["pelvis_height_off_m"] is not None]
    return {
        "episodes": len(traces),
        "frames": int(sum(len(t.ee_pos_err_m) for t in traces)),
        "ee_pos_rmse_m": float(np.sqrt(np.mean(pos**2))),
        "ee_pos_std_m": float(np.std(pos)),
        "ee_rot_err_rad": float(np.mean(rot)),
        "ee_rot_std_rad": float(np.std(rot)),
        "ee_jerk_rms": float(np.sqrt(np.mean(jerk**2))) if len(jerk) else 0.0,
        "joint_rmse_rad": float(np.sqrt(np.mean(joints**2))),
        "root_frames": int(len(root_disp)),
        "root_disp_err_m": float(np.sqrt(np.mean(root_disp**2))) if len(root_disp) else 0.0,
        "root_yaw_err_rad": float(np.sqrt(np.mean(root_yaw**2))) if len(root_yaw) else 0.0,
        "fall_rate": float(np.mean([t.fell for t in traces])),
        "fall_rate_ci95": list(wilson_interval(sum(t.fell for t in traces), len(traces))),
        "ee_lost_rate": float(np.mean([np.max(t.ee_pos_err_m) > EE_LOST_M for t in traces])),
        "ends": {end: sum(t.end == end for t in traces) for end in sorted({t.end for t in traces})},
        "fall_times_s": [round(len(t.ee_pos_err_m) * t.dt, 2) for t in traces if t.fell],
        "falls_per_min": float(sum(t.fell for t in traces) / (sum(len(t.ee_pos_err_m) * t.dt for t in traces) / 60.0)),
        "fall_causes": {c: sum(f["cause"] == c for f in falls) for c in FALL_CAUSES},
        "falls": falls,
        "falls_pelvis": {"below_reference": sum(off < 0 for off in pelvis_offs),
                         "above_reference": sum(off >= 0 for off in pelvis_offs)},
    }


def summarize_by_clip(traces: list[EpisodeTrace]) -> dict:
    """``summarize`` of the traces that recorded a frame, with ``per_clip``: the same per clip name
    (in order of first appearance). An episode that ended at its first step has no frame to judge."""
    traces = [t for t in traces if t.ee_pos_err_m]
    result = summarize(traces)
    result["per_clip"] = {name: summarize([t for t in traces if t.clip == name])
                          for name in dict.fromkeys(t.clip for t in traces)}
    return result


def pool_results(results: list[dict]) -> dict:
    """One summary of several evaluations (``summarize``'s results, e.g. one per seed): episodes and
    falls add up; the errors are pooled over every frame (RMS and means weighted by frames)."""
    if not results:
        raise ValueError("pool_results: no evaluations")
    frames = np.array([r["frames"] for r in results], float)
    episodes = int(sum(r["episodes"] for r in results))
    falls = int(sum(round(r["fall_rate"] * r["episodes"]) for r in results))

    def rms(key: str, weights: np.ndarray = frames) -> float:
        return float(np.sqrt(np.sum(weights * np.square([r[key] for r in results])) / max(weights.sum(), 1)))

    root = {}
    if all("root_frames" in r for r in results):  # results.json files written before it was reported
        root_frames = np.array([r["root_frames"] for r in results], float)
        root = {"root_frames": int(root_frames.sum()), "root_disp_err_m": rms("root_disp_err_m", root_frames),
                "root_yaw_err_rad": rms("root_yaw_err_rad", root_frames)}

    return {
        "evaluations": len(results), "episodes": episodes, "falls": falls, "frames": int(frames.sum()),
        "fall_rate": falls / episodes, "fall_rate_ci95": list(wilson_interval(falls, episodes)),
        "ee_pos_rmse_m": rms("ee_pos_rmse_m"),
        "ee_rot_err_rad": float(np.sum(frames * [r["ee_rot_err_rad"] for r in results]) / frames.sum()),
        "ee_jerk_rms": rms("ee_jerk_rms"), "joint_rmse_rad": rms("joint_rmse_rad"),
        "ee_lost_rate": float(sum(r["ee_lost_rate"] * r["episodes"] for r in results) / episodes), **root,
    }


def markdown_table(result: dict) -> str:
    cols = ("episodes", "ee_pos_rmse_m", "ee_pos_std_m", "ee_rot_err_rad", "ee_rot_std_rad", "ee_jerk_rms",
            "joint_rmse_rad", "root_disp_err_m", "root_yaw_err_rad", "fall_rate", "ee_lost_rate")
    lines = ["| clip | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]

    def row(name, r):
        # results.json files written before root tracking was reported lack its columns
        cells = [f"{r[c]:.4g}" if isinstance(r.get(c), float) else str(r.get(c, "-")) for c in cols]
        return f"| {name} | " + " | ".join(cells) + " |"

    lines += [row(name, r) for name, r in result["per_clip"].items()]
    lines.append(row("**all**", result))
    lines.append("")
    lines.append("episode ends: " + ", ".join(f"{k} {v}" for k, v in result["ends"].items()))
    falls = [f"{name} at {', '.join(f'{t:g}' for t in r['fall_times_s'])} s"
             for name, r in result["per_clip"].items() if r["fall_times_s"]]
    # results.json files written before the interval was reported: work it out from the counts
    lo, hi = result.get("fall_rate_ci95") or wilson_interval(round(result["fall_rate"] * result["episodes"]),
                                                             result["episodes"])
    lines.append(f"fall rate {result['fall_rate']:.3g} (95% interval {lo:.3g}-{hi:.3g}); "
                 f"falls per minute: {result['falls_per_min']:.3g}" + ("; " + "; ".join(falls) if falls else ""))
    causes = result.get("fall_causes")  # absent in results.json files written before it was reported
    if causes and any(causes.values()):
        lines.append(f"falls by what pushed in the {FALL_WINDOW_S:g} s before (spring >= {SPRING_CAUSE_N:g} N): "
                     + ", ".join(f"{c} {k}" for c, k in causes.items()))
    pelvis = result.get("falls_pelvis")  # absent in results.json files written before it was reported
    if pelvis and any(pelvis.values()):
        lines.append(f"falls by the pelvis against the reference's height just before: sank below it "
                     f"{pelvis['below_reference']}, stayed above it {pelvis['above_reference']}")
    return "\n".join(lines)
