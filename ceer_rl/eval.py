"""``ceer-eval``: evaluate policies on the CEER tasks.

  ceer-eval tracking --policy PATH --motions PATH... [--pushes off|default|springs|kicks]
                     [--episodes N] [--seed S] [--out DIR] [--num-envs N]
  ceer-eval tracking --policy PATH --split held_out ...   (the manifest's floor clips of a split)
  ceer-eval bins --policy PATH [--top N] [--out DIR]       (where a run starts its episodes)
  ceer-eval pull --policy PATH --motions CLIP [--point torso|left_hand|right_hand] [--force-n F]
                 [--on-s T0] [--off-s T1] [--directions K] [--per-direction M] [--out DIR]
                                                          (a known push: falls per direction)

``--policy``: a checkpoint file (``model_*.pt``) or a folder holding ``model.pt`` (or
the latest ``model_<it>.pt``) and the run's ``config.yaml``. ``--motions``: clips or
folders of clips, any npz in the format (not only the library's); ``--split train|held_out``
instead: the floor clips of that split in ``motion_data/manifest.yaml`` (fetched and
retargeted into the library by ``make assets``). ``--episodes``:
rollouts in total, spread over the clips in turn, each from the clip's start to its
end or a fall. A fall: the pelvis height or tilt is off the reference's (the training
terminations ``anchor_height``, ``anchor_orientation``) or the simulation went unstable;
the hand and foot deviation terminations of training are off, so a stray hand is measured
(``ee_lost_rate``: episodes with a hand > 0.4 m from its target) rather than ending the
episode. Each episode's end reason is counted in ``ends``. Pushes ``default``: the spring
forces and the pelvis kicks of the task's defaults, whatever ``force_mode_probs``,
``force_cfg`` or ``push_speed_m_s`` a run trained with; ``springs`` or ``kicks``: only one of
them; ``off``: neither. Evaluation has no
observation noise and no domain randomisation. Each fall is listed in ``falls`` with what
pushed the robot in the 1.5 s before it (peak spring force per point, the last kick), and
``fall_causes`` counts them by cause; ``falls_pelvis`` counts them by whether the pelvis sank
below the reference's height or stayed above a reference that went down.
Prints a markdown table; writes ``DIR/results.json`` atomically.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf

from ceer_envs import math_np
from ceer_envs.mdp import state
from ceer_envs.mdp.events import PUSH_EVENT
from ceer_envs.mdp.motion_reference import default_manifest
from ceer_envs.motion.manifest import SPLITS, clip_paths, read_manifest
from ceer_envs.tasks.track import DEFAULT_PUSH_INTERVAL_S, DEFAULT_PUSH_SPEED_M_S
from ceer_rl.config import make_env, runner_cfg
from ceer_rl.metrics import FALL_WINDOW_S, SPRING_CAUSE_N, EpisodeTrace, summarize, wilson_interval
from ceer_rl.rsl_adapter import RslVecEnv, latest_checkpoint, load_policy

FAILURE_TERMS_EXCLUDED = ("time_out", "motion_end")
PUSH_MODES = ("off", "default", "springs", "kicks")
"""``--pushes``: off: neither disturbance; default: the spring forces at the hands and
torso and the pelvis kicks of training; springs / kicks: only one of the two (which one fells it)."""


def end_reasons(env) -> np.ndarray:
    """(N,) why each world's episode would end at the last step: the first failure termination in
    the task's order, ``unstable``, or ``clip_end`` (no failure: the clip's end or still running)."""
    reason = np.full(env.num_envs, "clip_end", dtype=object)
    for name, mask in reversed(env.terminations.masks.items()):
        if name not in FAILURE_TERMS_EXCLUDED:
            reason[mask] = name
    reason[env.unstable] = "unstable"
    return reason


def resolve_policy(path: Path) -> tuple[Path, Path]:
    """(checkpoint, config.yaml) of a policy path; raises FileNotFoundError with what is missing."""
    path = Path(path)
    if path.is_dir():
        ckpt = path / "model.pt" if (path / "model.pt").exists() else latest_checkpoint(path)
        if ckpt is None:
            raise FileNotFoundError(f"{path}: no model.pt or model_<it>.pt inside")
        folder = path
    else:
        ckpt, folder = path, path.parent
    config = folder / "config.yaml"
    if not ckpt.exists():
        raise FileNotFoundError(f"{ckpt}: no such checkpoint")
    if not config.exists():
        raise FileNotFoundError(f"{config}: the run's resolved config must sit beside the checkpoint")
    return ckpt, config


def evaluation_config(cfg, motions: list[Path], pushes: str = "default", source: Path | str = "config"):
    """The run's config ``cfg`` made into the evaluation's (modified in place and returned):
    the clips ``motions`` in full, no randomisation or observation noise, only falls end an
    episode early, and the disturbances of ``pushes`` (see PUSH_MODES)."""
    if cfg.stage.task != "CEER/G1Track-v0":
        raise ValueError(f"{source}: stage.task is {cfg.stage.task}; `ceer-eval tracking` needs CEER/G1Track-v0")
    if pushes not in PUSH_MODES:
        raise ValueError(f"--pushes {pushes}: expected one of {', '.join(PUSH_MODES)}")
    tk = cfg.env.task_kwargs
    tk.motions = [str(m) for m in motions]
    tk.extra_motions = None
    tk.split = None
    tk.randomize = False
    tk.forces = pushes in ("default", "springs")
    tk.force_mode_probs = None  # the default force modes, whatever the policy trained with
    tk.force_cfg = None  # the default springs too
    tk.push_speed_m_s = DEFAULT_PUSH_SPEED_M_S if pushes in ("default", "kicks") else 0.0
    tk.push_interval_s = list(DEFAULT_PUSH_INTERVAL_S)
    tk.episode_length_s = 1e6  # the clip's end ends an episode
    tk.terminate_on_tracking_error = False  # only falls (and the clip's end) end an episode
    tk.bin_failures = None  # the playlist plays clips in turn: no adaptive bins
    tk.bin_group_shares = None  # (nor shares of them; the evaluated clips' folders may differ)
    tk.mirrored_clips = False  # the clips asked for, as they are
    cfg.env.obs_noise = False
    return cfg


def evaluate_tracking(policy: Path, motions: list[Path], pushes: str = "default", episodes: int = 20,
                      seed: int = 0, num_envs: int = 16) -> dict:
    ckpt, config_path = resolve_policy(policy)
    cfg = evaluation_config(OmegaConf.load(config_path), motions, pushes, source=config_path)
    n = max(1, min(num_envs, episodes))
    env = make_env(cfg, num_envs=n, seed=seed)
    motion, forces = env.components["motion"], env.components["forces"]
    lib = motion.library
    motion.set_playlist([i % lib.num_clips for i in range(episodes)])
    env.reset(seed=seed)
    act = load_policy(ckpt, env, runner_cfg(cfg))
    rsl = RslVecEnv(env)

    traces = [EpisodeTrace(clip=lib.names[i % lib.num_clips], dt=env.step_dt) for i in range(episodes)]
    wrist = np.array([env.model.body(f"{s}_wrist_yaw_link").id for s in ("left", "right")])
    kicked = env.events_fired.get(PUSH_EVENT, np.zeros(n, dtype=bool))
    done_episodes = 0
    t0 = time.perf_counter()
    obs = rsl.get_observations()
    while done_episodes < episodes:
        with torch.inference_mode():
            actions = act(obs)
        live = motion.episode_ids.copy()
        obs, _, _, _ = rsl.step(actions)
        finished = env.terminated | env.truncated
        reason = end_reasons(env)
        failed = reason != "clip_end"
        pelvis_off_m = state.root_pos_w(env)[:, 2] - motion.body_pos_target_w[:, 0, 2]
        for w in range(n):
            e = live[w]
            if e < 0:
                continue
            tr = traces[e]
            if finished[w]:
                tr.fell = bool(failed[w])
                tr.end = str(reason[w])
                done_episodes += 1
                continue
            if kicked[w]:
                tr.kick_frames.append(len(tr.ee_pos_err_m))
            tr.force_xy_n.append(np.linalg.norm(forces.force_w[w, :, :2], axis=-1))
            hand = forces.point_pos_w(env)[w, :2]
            tr.ee_pos_w.append(hand.copy())
            tr.ee_pos_err_m.append(np.linalg.norm(hand - forces.x_imp_w[w, :2], axis=-1))
            rel = math_np.quat_mul(math_np.quat_conj(env.sim.xquat[w, wrist]), motion.body_quat_target_w[w, wrist - 1])
            tr.ee_rot_err_rad.append(np.linalg.norm(math_np.quat_to_rotvec(rel), axis=-1))
            tr.joint_err_rad.append(state.joint_pos(env)[w] - motion.frame.joint_pos[w])
            tr.pelvis_height_off_m.append(float(pelvis_off_m[w]))
        if (motion.episode_ids < 0).all() and done_episodes < episodes:
            break  # cannot happen: every live episode ends by its clip's end
    wall = time.perf_counter() - t0
    traces = [t for t in traces if t.ee_pos_err_m]
    result = summarize(traces)
    result["per_clip"] = {name: summarize([t for t in traces if t.clip == name])
                          for name in dict.fromkeys(t.clip for t in traces)}
    result.update({"policy": str(ckpt), "pushes": pushes, "seed": seed, "wall_s": round(wall, 1),
                   "motions": [str(m) for m in motions]})
    return result


def split_clips(split: str) -> list[Path]:
    """The library files of the manifest's floor clips of ``split`` (all of them must exist)."""
    paths = clip_paths(read_manifest(default_manifest()), split=split)
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"--split {split}: {len(missing)} clips of {default_manifest()} are not in the "
                                f"library (first: {missing[0]}); run `make assets`")
    return paths


def markdown_table(result: dict) -> str:
    cols = ("episodes", "ee_pos_rmse_m", "ee_pos_std_m", "ee_rot_err_rad", "ee_rot_std_rad", "ee_jerk_rms",
            "joint_rmse_rad", "fall_rate", "ee_lost_rate")
    lines = ["| clip | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]

    def row(name, r):
        cells = [f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in cols]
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


def write_json_atomic(obj: dict, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(obj, indent=1))
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ceer-eval", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("tracking", help="whole-body tracking of clips (teacher)")
    p.add_argument("--policy", type=Path, required=True)
    clips = p.add_mutually_exclusive_group(required=True)
    clips.add_argument("--motions", type=Path, nargs="+")
    clips.add_argument("--split", choices=SPLITS, help="the manifest's floor clips of this split")
    p.add_argument("--pushes", choices=PUSH_MODES, default="default",
                   help="default: training's spring forces and pelvis kicks; springs or kicks: one; off: neither")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--num-envs", type=int, default=16, help="worlds simulated at once")
    p.add_argument("--out", type=Path, default=Path("eval_out"))
    b = sub.add_parser("bins", help="which clips a tracking run starts its episodes in (a checkpoint's adaptive bins)")
    b.add_argument("--policy", type=Path, required=True)
    b.add_argument("--top", type=int, default=10, help="clips listed, by share of episodes")
    b.add_argument("--out", type=Path, default=None, help="also write DIR/bins.json")
    q = sub.add_parser("pull", help="a known horizontal push at one point: in which directions the policy falls")
    q.add_argument("--policy", type=Path, required=True)
    q.add_argument("--motions", type=Path, required=True, help="one clip (npz)")
    q.add_argument("--point", default="torso", help="left_hand, right_hand or torso")
    q.add_argument("--force-n", type=float, default=20.0)
    q.add_argument("--on-s", type=float, default=1.0, help="the force starts this long into the clip (s)")
    q.add_argument("--off-s", type=float, default=3.0, help="and stops here (s)")
    q.add_argument("--directions", type=int, default=8, help="headings, evenly spaced; 0 deg: forward")
    q.add_argument("--per-direction", type=int, default=6, help="episodes per heading")
    q.add_argument("--seed", type=int, default=0)
    q.add_argument("--out", type=Path, default=None, help="also write DIR/pull.json")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    if args.cmd == "bins":
        return _bins_main(args)
    if args.cmd == "pull":
        return _pull_main(args)
    return _report(lambda: evaluate_tracking(args.policy, args.motions or split_clips(args.split), args.pushes,
                                             args.episodes, args.seed, args.num_envs),
                   markdown_table, args.out / "results.json")


def _report(compute, fmt, json_path: Path | None) -> int:
    """Run one subcommand: ``compute()`` its result (a bad input is one error line, exit 1),
    print ``fmt(result)``, and write it to ``json_path`` atomically unless that is None."""
    try:
        result = compute()
    except (FileNotFoundError, ValueError, KeyError) as exc:
        print(f"ceer-eval: error: {exc}", file=sys.stderr)
        return 1
    print(fmt(result))
    if json_path is not None:
        write_json_atomic(result, json_path)
        print(f"\nwrote {json_path}")
    return 0


def _pull_main(args) -> int:
    from ceer_rl.pull_test import format_pull, pull_test

    def compute():
        if not args.motions.is_file():
            raise FileNotFoundError(f"--motions {args.motions}: not a clip file (npz)")
        return pull_test(args.policy, args.motions, args.point, args.force_n, args.on_s, args.off_s,
                         args.directions, args.per_direction, args.seed)

    return _report(compute, format_pull, None if args.out is None else args.out / "pull.json")


def _bins_main(args) -> int:
    from ceer_rl.bins_report import bins_report, format_report

    def compute():
        ckpt, config = resolve_policy(args.policy)
        return bins_report(ckpt, config, top=args.top)

    return _report(compute, format_report, None if args.out is None else args.out / "bins.json")


if __name__ == "__main__":
    sys.exit(main())
