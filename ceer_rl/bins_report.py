"""Where a tracking run starts its episodes: the adaptive bins kept in a checkpoint.

``ceer-eval bins --policy PATH [--top N] [--out DIR]`` reads the motion library's bin failure
rates from a checkpoint's ``env_state`` and the run's ``bin_uniform_ratio`` and
``bin_group_shares`` from the ``config.yaml`` beside it, and reports which clips take the
episodes: the share of episodes that start in each clip, and how much of them go to bins
that (nearly) always fail.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf

from ceer_envs.motion.library import DEFAULT_UNIFORM_RATIO, bin_group_index, group_share_indices, start_probabilities

ALWAYS_FAILING = 0.9  # a bin whose failure rate is at least this "always fails"


def bins_report(checkpoint: Path, config: Path, top: int = 10) -> dict:
    """The sampling summary of ``checkpoint``'s bins under ``config``'s uniform ratio."""
    state = torch.load(checkpoint, map_location="cpu", weights_only=False)
    try:
        lib = state["env_state"]["motion"]["library"]
    except (KeyError, TypeError):
        raise ValueError(f"{checkpoint}: no env_state.motion.library (a checkpoint of a tracking run, "
                         "written since checkpoints keep the adaptive bins, is needed)") from None
    names, counts = list(lib["clip_names"]), np.asarray(lib["clip_bins"], int)
    rate = np.asarray(lib["bin_failure_rate"], float)
    if counts.sum() != len(rate) or len(names) != len(counts):
        raise ValueError(f"{checkpoint}: env_state has {len(names)} clips with {counts.sum()} bins "
                         f"but {len(rate)} failure rates")
    cfg = OmegaConf.load(config)
    # configs written before the option: the library's default
    ratio = float(OmegaConf.select(cfg, "env.task_kwargs.bin_uniform_ratio", default=DEFAULT_UNIFORM_RATIO))
    clip_of_bin = np.repeat(np.arange(len(names)), counts)
    shares = OmegaConf.select(cfg, "env.task_kwargs.bin_group_shares", default=None)
    shares = OmegaConf.to_container(shares) if shares else {}
    if shares and len(lib.get("clip_groups", ())) != len(names):
        raise ValueError(f"{checkpoint}: {config} sets env.task_kwargs.bin_group_shares but env_state has no "
                         "clip_groups for its clips (a checkpoint written since they are kept is needed)")
    group_names, bin_group = bin_group_index(lib["clip_groups"], clip_of_bin) if shares else ([], None)
    p = start_probabilities(rate, ratio, bin_group, group_share_indices(
        shares, group_names, field=f"{config}: env.task_kwargs.bin_group_shares"))
    share = np.bincount(clip_of_bin, weights=p, minlength=len(names))
    mean_rate = np.bincount(clip_of_bin, weights=rate, minlength=len(names)) / counts
    failing = rate >= ALWAYS_FAILING
    order = np.argsort(-share, kind="stable")[:top]
    return {
        "checkpoint": str(checkpoint), "iteration": int(state.get("iter", -1)), "uniform_ratio": ratio,
        "group_shares": shares,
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
