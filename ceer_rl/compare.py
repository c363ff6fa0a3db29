"""``ceer-eval compare``: policies side by side on the same episodes.

Each policy plays the same clips with the same pushes on every seed of ``seeds`` (``episodes``
per seed, as ``ceer-eval tracking``); the seeds' results are pooled per policy
(:func:`ceer_rl.metrics.pool_results`) and each policy's falls are set against the first's by a
two-proportion z (pooled standard error): |z| >= 2 is about the 95% level, which with 20%
falls takes some 200 episodes a side to reach for a halving. Checkpoints this close in
behaviour differ by less than their seed-to-seed noise, which is why one seed never ranks them.

Every (policy, seed) evaluation is written to ``OUT/<i>_<policy>/seed_<s>.json`` as it finishes
(atomically), so an interrupted comparison resumes where it stopped when run again; a file left
by other settings (clips, pushes, episodes, worlds, ``--true-groups``) is an error rather than mixed in.
``OUT/compare.json`` holds the pooled result.
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Callable
from pathlib import Path

from ceer_envs.atomic import write_json_atomic
from ceer_rl.metrics import pool_results


def two_proportion_z(k_a: int, n_a: int, k_b: int, n_b: int) -> float:
    """z of the difference of rates k_b / n_b - k_a / n_a under the pooled rate (0 when the pooled
    rate is 0 or 1: nothing differs)."""
    if n_a <= 0 or n_b <= 0:
        raise ValueError(f"two_proportion_z: episodes {n_a}, {n_b}; expected positive counts")
    pooled = (k_a + k_b) / (n_a + n_b)
    se = math.sqrt(pooled * (1.0 - pooled) * (1.0 / n_a + 1.0 / n_b))
    return 0.0 if se == 0.0 else (k_b / n_b - k_a / n_a) / se


def _folder_name(index: int, policy: Path) -> str:
    return f"{index}_" + (re.sub(r"[^A-Za-z0-9._-]+", "_", str(policy)).strip("_") or "policy")


def _check_inputs(policies: list[Path], seeds: list[int], episodes: int, num_envs: int) -> None:
    if not policies:
        raise ValueError("--policies: none given; expected one or more checkpoints or run folders")
    if len(set(map(str, policies))) != len(policies):
        raise ValueError(f"--policies: {[str(p) for p in policies]} names a policy twice")
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds: {seeds}; expected one or more different seeds")
    if episodes < 1 or num_envs < 1:
        raise ValueError(f"--episodes {episodes}, --num-envs {num_envs}: expected positive counts")


def _cached(path: Path, settings: dict) -> dict | None:
    """The evaluation stored at ``path`` if it was made with ``settings``; None if there is none."""
    if not path.is_file():
        return None
    try:
        result = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not a JSON evaluation ({exc}); delete it to evaluate again") from exc
    stored = result.get("compare_settings", {})
    differing = sorted(k for k in set(stored) | set(settings) if stored.get(k) != settings.get(k))
    if differing:
        was, now = [stored.get(k) for k in differing], [settings.get(k) for k in differing]
        raise ValueError(f"{path}: made with other settings ({', '.join(differing)}: {was} against {now}); "
                         "use another --out or delete it")
    return result


def compare(policies: list[Path], motions: list[Path], pushes: str, seeds: list[int], episodes: int,
            num_envs: int, out_dir: Path, log: Callable[[str], None] = print,
            true_groups: tuple[str, ...] = ()) -> dict:
    """Evaluate every policy on every seed (resuming from ``out_dir``) and pool; see the module docstring."""
    from ceer_rl.eval import evaluate_tracking

    _check_inputs(policies, seeds, episodes, num_envs)
    common = {"motions": [str(m) for m in motions], "pushes": pushes, "episodes": episodes, "num_envs": num_envs}
    if true_groups:  # (absent otherwise: earlier results stay valid)
        common["true_groups"] = list(true_groups)
    total, done = len(policies) * len(seeds), 0
    rows = []
    for i, policy in enumerate(policies):
        per_seed, falls_per_seed = [], []
        for seed in seeds:
            settings = {**common, "policy": str(policy), "seed": seed}
            path = out_dir / _folder_name(i, policy) / f"seed_{seed}.json"
            result = _cached(path, settings)
            done += 1
            if result is None:
                t0 = time.perf_counter()
                result = evaluate_tracking(policy, motions, pushes, episodes, seed, num_envs, true_groups=true_groups)
                result["compare_settings"] = settings
                write_json_atomic(path, result)
                how = f"{time.perf_counter() - t0:.0f} s"
            else:
                how = "stored"
            falls = round(result["fall_rate"] * result["episodes"])
            log(f"[compare {done}/{total}] {policy} seed {seed}: {falls} of {result['episodes']} fell, "
                f"eps_p {result['ee_pos_rmse_m']:.4f} m ({how})")
            per_seed.append(result)
            falls_per_seed.append(falls)
        pooled = pool_results(per_seed)
        pooled["falls_per_seed"] = falls_per_seed
        rows.append({"policy": str(policy), **pooled})
    first = rows[0]
    for row in rows:
        row["falls_z_vs_first"] = two_proportion_z(first["falls"], first["episodes"], row["falls"], row["episodes"])
    result = {**common, "seeds": list(seeds), "policies": rows}
    write_json_atomic(out_dir / "compare.json", result)
    return result


def format_compare(result: dict) -> str:
    cols = ("episodes", "falls", "fall rate (95%)", "falls per seed", "z vs first", "ee_pos_rmse_m",
            "ee_rot_err_rad", "ee_jerk_rms")
    true = f", the policies reading {' and '.join(result['true_groups'])} true" if result.get("true_groups") else ""
    lines = [f"pushes {result['pushes']}, seeds {', '.join(map(str, result['seeds']))}, "
             f"{result['episodes']} episodes per seed{true}", "",
             "| policy | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]
    for r in result["policies"]:
        lo, hi = r["fall_rate_ci95"]
        lines.append(f"| {r['policy']} | {r['episodes']} | {r['falls']} | {r['fall_rate']:.3f} ({lo:.3f}-{hi:.3f}) | "
                     f"{' '.join(map(str, r['falls_per_seed']))} | {r['falls_z_vs_first']:+.2f} | "
                     f"{r['ee_pos_rmse_m']:.4f} | {r['ee_rot_err_rad']:.4f} | {r['ee_jerk_rms']:.1f} |")
    return "\n".join(lines)
