"""``ceer-eval pull``: a known push, and in which directions it fells the policy.

A horizontal force of ``force_n`` at one push point (a hand or the torso) is applied, as the
springs' force is, from ``on_s`` to ``off_s`` seconds into the clip, in ``directions`` headings
spaced evenly around the robot (0 deg: the pelvis's forward direction at each step, 90 deg: its
left), ``per_direction`` episodes each; no random pushes, no randomisation, no observation noise.
Episodes play the clip from its start and end at its end or a fall (as in ``ceer-eval tracking``).
Unlike the random default pushes this gives a count per direction with no push-sampling noise,
which tells which pull the policy cannot take.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ceer_envs.mdp.forces import POINT_NAMES
from ceer_envs.tasks import track_eval as te
from ceer_rl.config import runner_cfg
from ceer_rl.eval import load_tracking_run, make_eval_env
from ceer_rl.rsl_adapter import load_policy


def pull_forces_w(yaw: np.ndarray, angle_rad: np.ndarray, force_n: float, point: int) -> np.ndarray:
    """(N, 3 points, 3): ``force_n`` at ``point`` along ``angle_rad`` from the heading ``yaw``."""
    f = np.zeros((len(yaw), len(POINT_NAMES), 3))
    f[:, point, 0] = force_n * np.cos(yaw + angle_rad)
    f[:, point, 1] = force_n * np.sin(yaw + angle_rad)
    return f


def pull_test(policy: Path, clip: Path, point: str = "torso", force_n: float = 20.0, on_s: float = 1.0,
              off_s: float = 3.0, directions: int = 8, per_direction: int = 6, seed: int = 0) -> dict:
    if point not in POINT_NAMES:
        raise ValueError(f"--point {point}: expected one of {', '.join(POINT_NAMES)}")
    if not (force_n >= 0.0 and 0.0 <= on_s < off_s and directions >= 1 and per_direction >= 1):
        raise ValueError(f"pull: need force_n >= 0, 0 <= on_s < off_s, directions >= 1 and per_direction >= 1; got "
                         f"{force_n}, {on_s}, {off_s}, {directions}, {per_direction}")
    ckpt, cfg = load_tracking_run(policy)
    n = directions * per_direction
    env = make_eval_env(cfg, [Path(clip)], "off", n, seed)
    te.play_clips(env, [0] * n)
    env.reset(seed=seed)
    act = load_policy(ckpt, env, runner_cfg(cfg))
    angle = np.repeat(np.arange(directions) * 2.0 * np.pi / directions, per_direction)
    p = POINT_NAMES.index(point)
    fell = np.zeros(n, dtype=bool)
    done = np.zeros(n, dtype=bool)
    step = 0  # every episode starts together, at the clip's start
    fall_time = np.full(n, np.nan)
    while not done.all():
        t = step * env.step_dt
        on = (t >= on_s) & (t < off_s) & ~done
        te.set_probe_force(env, pull_forces_w(te.readout(env).heading_yaw_rad, angle, force_n, p) * on[:, None, None])
        live = te.episode_ids(env) >= 0
        env.step_inplace(act(env.observations()))
        failed = te.is_fall(te.end_reasons(env))
        step += 1
        ended = te.episode_ended(env) & live & ~done
        fall_time[ended & failed] = step * env.step_dt
        fell |= ended & failed
        done |= ended | ~live
    per_dir = fell.reshape(directions, per_direction).sum(axis=1)
    return {"policy": str(ckpt), "clip": str(clip), "point": point, "force_n": force_n, "on_s": on_s, "off_s": off_s,
            "per_direction": per_direction, "seed": seed,
            "directions_deg": [round(float(np.degrees(a)), 1) for a in angle[::per_direction]],
            "falls_per_direction": per_dir.tolist(), "falls": int(fell.sum()), "episodes": n,
            "fall_times_s": sorted(round(float(x), 2) for x in fall_time[fell])}


def format_pull(r: dict) -> str:
    head = "| direction (deg, 0 forward, 90 left) | " + " | ".join(f"{d:g}" for d in r["directions_deg"]) + " |"
    sep = "|---|" + "---:|" * len(r["directions_deg"])
    row = f"| falls of {r['per_direction']} | " + " | ".join(str(k) for k in r["falls_per_direction"]) + " |"
    return "\n".join([f"{r['force_n']:g} N at the {r['point']} from {r['on_s']:g} to {r['off_s']:g} s, "
                      f"{Path(r['clip']).stem}: {r['falls']} falls of {r['episodes']}", "", head, sep, row])
