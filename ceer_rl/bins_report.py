"""Where a tracking run starts its episodes: the adaptive bins kept in a checkpoint.

``ceer-eval bins --policy PATH [--top N] [--out DIR]`` reads the motion library's bins from a
checkpoint's env state and the run's sampling settings (``task.motion``) from the
``config.yaml`` beside it, and reports which clips take the episodes: the share of episodes that
start in each clip, and how much of them go to bins that (nearly) always fail.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ceer_envs.tasks.track_eval import adaptive_bins
from ceer_rl.config import task_of
from ceer_rl.eval import load_tracking_run
from ceer_rl.rsl_adapter import checkpoint_env_state, checkpoint_iteration, load_checkpoint

ALWAYS_FAILING = 0.9  # a bin whose failure rate is at least this "always fails"


def bins_report(policy: Path, top: int = 10) -> dict:
    """The sampling summary of the bins of the checkpoint ``policy`` under its run's settings."""
    ckpt, cfg = load_tracking_run(policy)
    state = load_checkpoint(ckpt)
    motion = task_of(cfg).motion
    bins = adaptive_bins(checkpoint_env_state(state) or {}, motion, where=str(ckpt))
    names, p, rate, clip_of_bin = bins.clip_names, bins.start_probability, bins.failure_rate, bins.clip_of_bin
    counts = np.bincount(clip_of_bin, minlength=len(names))
    share = np.bincount(clip_of_bin, weights=p, minlength=len(names))
    mean_rate = np.bincount(clip_of_bin, weights=rate, minlength=len(names)) / counts
    failing = rate >= ALWAYS_FAILING
    order = np.argsort(-share, kind="stable")[:top]
    return {
        "checkpoint": str(ckpt), "iteration": checkpoint_iteration(state), "uniform_ratio": motion.bin_uniform_ratio,
        "group_shares": dict(motion.bin_group_shares or {}),
        "bins": int(len(rate)), "clips": len(names),
        "always_failing_bins": int(failing.sum()), "always_failing_share": float(p[failing].sum()),
        "top_clips": [{"clip": names[i], "bins": int(counts[i]), "mean_failure_rate": float(mean_rate[i]),
                       "episode_share": float(share[i])} for i in order],
    }


def format_report(r: dict) -> str:
    lines = [f"{r['checkpoint']} (iteration {r['iteration']}): {r['clips']} clips, {r['bins']} bins, "
             f"uniform ratio {r['uniform_ratio']:g}"
             + "".join(f", {g} {s:g} of the starts" for g, s in r.get("group_shares", {}).items()),
             f"bins failing >= {ALWAYS_FAILING:g} of their episodes: {r['always_failing_bins']}, "
             f"taking {100 * r['always_failing_share']:.1f}% of the episodes", "",
             "| clip | bins | mean failure rate | share of episodes |", "|---|---:|---:|---:|"]
    lines += [f"| {c['clip']} | {c['bins']} | {c['mean_failure_rate']:.3f} | {100 * c['episode_share']:.1f}% |"
              for c in r["top_clips"]]
    return "\n".join(lines)
