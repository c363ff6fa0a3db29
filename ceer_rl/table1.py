"""``ceer-eval table1``: the paper's Table I for a set of runs (the ablations), with and without pushes.

Each run (a run folder or a shipped checkpoint folder) is evaluated by ``ceer-eval tracking`` on the
same clips, once with ``--pushes off`` and once with ``--pushes default``. Per run and push mode the
table gives eps_p (``ee_pos_rmse_m``) and its std, eps_r (``ee_rot_err_rad``) and its std, the RMS
jerk of the hands, the fall rate and the root tracking; each run's training budget (iterations, env
steps, wall time of collection and learning) comes from its card (a shipped checkpoint) or from its
own TensorBoard logs (a run folder). ``table1.json`` holds it all.
"""

from __future__ import annotations

import json
from pathlib import Path

from ceer_rl.config import load_run_config
from ceer_rl.eval import evaluate_tracking, resolve_policy
from ceer_rl.rsl_adapter import checkpoint_iteration, load_checkpoint
from ceer_rl.ship import learning_curve

PUSHES = ("off", "default")
COLUMNS = {"eps_p_m": "ee_pos_rmse_m", "eps_p_std_m": "ee_pos_std_m", "eps_r_rad": "ee_rot_err_rad",
           "eps_r_std_rad": "ee_rot_std_rad", "jerk_rms": "ee_jerk_rms", "fall_rate": "fall_rate",
           "root_disp_err_m": "root_disp_err_m", "root_yaw_err_rad": "root_yaw_err_rad"}
"""Table I's columns and the ``ceer-eval tracking`` result each one is."""


def run_budget(policy: Path) -> dict:
    """Iterations, env steps and training wall time (s) of the checkpoint ``policy`` resolves to."""
    ckpt, config = resolve_policy(Path(policy))
    card = config.parent / "card.json"
    if card.is_file():
        c = json.loads(card.read_text())
        return {"iterations": int(c["iterations"]), "env_steps": int(c["env_steps"]),
                "train_wall_s": float(c["train_wall_s"]), "from": str(card)}
    cfg = load_run_config(config)
    iterations = checkpoint_iteration(load_checkpoint(ckpt)) + 1
    steps_per_it = int(cfg.env.num_envs) * int(cfg.algo.num_steps_per_env)
    _, wall = learning_curve(config.parent, iterations, steps_per_it, None)
    return {"iterations": iterations, "env_steps": iterations * steps_per_it, "train_wall_s": round(wall, 1),
            "from": str(ckpt)}


def run_name(policy: Path) -> str:
    """The run's ablation (``ablation.name`` of its config) and seed, else its folder's name."""
    _, config = resolve_policy(Path(policy))
    cfg = load_run_config(config)
    ablation = cfg.get("ablation", {}).get("name") if cfg.get("ablation") else None
    return f"{ablation}-seed{cfg.seed}" if ablation else config.parent.name


def table1(runs: list[Path], motions: list[Path], episodes: int, seed: int = 0, num_envs: int = 16) -> dict:
    """Evaluate every run with and without pushes (see the module docstring)."""
    if not runs:
        raise ValueError("table1: no runs")
    rows = []
    for run in runs:
        row = {"run": str(run), "name": run_name(run), "budget": run_budget(run)}
        for pushes in PUSHES:
            result = evaluate_tracking(run, motions, pushes=pushes, episodes=episodes, seed=seed, num_envs=num_envs)
            row[pushes] = {col: result[key] for col, key in COLUMNS.items()} | {"episodes": result["episodes"]}
        rows.append(row)
    return {"rows": rows, "motions": [str(m) for m in motions], "episodes": episodes, "seed": seed}


def format_table1(result: dict) -> str:
    head = ["run", "pushes", "eps_p (m)", "std", "eps_r (rad)", "std", "RMS jerk", "falls", "root (m)",
            "yaw (rad)", "iterations", "env steps", "train h"]
    lines = ["| " + " | ".join(head) + " |", "|---|---|" + "---:|" * (len(head) - 2)]
    for row in result["rows"]:
        b = row["budget"]
        for pushes in PUSHES:
            r = row[pushes]
            cells = [row["name"], pushes, f"{r['eps_p_m']:.4f}", f"{r['eps_p_std_m']:.4f}", f"{r['eps_r_rad']:.3f}",
                     f"{r['eps_r_std_rad']:.3f}", f"{r['jerk_rms']:.1f}", f"{r['fall_rate']:.3f}",
                     f"{r['root_disp_err_m']:.3f}", f"{r['root_yaw_err_rad']:.3f}", f"{b['iterations']:,}",
                     f"{b['env_steps']:,}", f"{b['train_wall_s'] / 3600:.2f}"]
            lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(f"{result['episodes']} episodes per run and push mode on "
                 f"{', '.join(Path(m).name for m in result['motions'])}, seed {result['seed']}")
    return "\n".join(lines)
