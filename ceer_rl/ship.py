"""Ship a trained checkpoint with its card: ``python -m ceer_rl.ship --run RUN --out checkpoints/NAME``.

Writes ``OUT/model.pt`` and the run's ``config.yaml`` beside it (``ceer-eval --policy OUT``
reads both). The shipped file is the run's latest save or, when the recipe's
``ship.average_saves`` is N > 1, the mean of its last save and the N - 1 saves before it at the
multiples of ``ship.every`` (``ceer_rl.average``). Beside it: ``CARD.md`` (the policy's interface, training compute, git
commit, package versions, one pooled evaluation table, the commands), ``card.json`` (the same as
data, with every evaluation given by ``--eval results.json ...``) and ``curve.csv`` (the learning
curve from the run's TensorBoard logs). ``--parent-card CARD.json``: the card of the shipped
checkpoint the run was resumed from, whose curve and wall time come first.

A student (``stage=student``) ships with its ONNX file (``ceer-export onnx``: ``OUT/policy.onnx``),
without its optimizer state and with its labelling teacher without the estimators' copy, so that
the folder stays within ``STUDENT_MAX_BYTES``; training from it starts a fresh optimizer. A walker
(``stage=walker``) ships without its optimizer state too.
``--scorecard OUT/scorecard.json`` (``ceer-eval scorecard`` on the shipped folder, then ship again
with it): the card gives its checks and links its video and plot.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import io
import json
import os
import platform
import shlex
import shutil
import subprocess
from importlib import metadata
from pathlib import Path

from omegaconf import ListConfig, OmegaConf

from ceer_envs.atomic import copy_atomic, write_json_atomic, write_text_atomic
from ceer_rl.average import existing_saves
from ceer_rl.config import load_run_config, make_env, runner_cfg
from ceer_rl.metrics import pool_results
from ceer_rl.rsl_adapter import (
    CHECKPOINT_PATTERN,
    atomic_torch_save,
    average_checkpoints,
    averaged_from,
    checkpoint_iteration,
    load_checkpoint,
    read_curve,
)
from ceer_rl.student import labelling_teacher_state
from ceer_robots.g1 import JOINT_DRIVES, JOINT_NAMES

PACKAGES = ("mujoco", "torch", "rsl-rl-lib", "gymnasium", "numpy", "hydra-core")
CURVE_FIELDS = ("iteration", "wall_s", "env_steps", "mean_episode_length", "mean_reward")
CARD_FIELDS = {"iterations": int, "train_wall_s": (int, float)}
LEAN_STAGES = ("student", "walker")
"""Stages shipped without their optimizer state (training from them starts a fresh one)."""
STUDENT_MAX_BYTES = 10_000_000
"""A shipped student's folder at most (checkpoint, ONNX file, card)."""


RUN_CONTROL_KEYS = ("stage", "resume_from")
"""Overrides that the card's commands give apart (``stage=``) or that say where a start went on
from, not what the run trains (``resume_from=``)."""


def override_key(override: str) -> str:
    """The config key a Hydra override sets (``+a.b=1`` -> ``a.b``)."""
    return override.lstrip("+~").split("=", 1)[0]


def run_overrides(run: Path) -> list[str]:
    """The command-line overrides of the run's latest start that change what it trains, from Hydra's
    ``RUN/.hydra/overrides.yaml`` (``ceer-train`` rewrites it, with ``config.yaml``, at every start):
    all but ``stage=``, ``resume_from=`` and Hydra's own settings. Empty when the run folder has no
    such file (a run trained before Hydra's output folder was kept)."""
    path = Path(run) / ".hydra" / "overrides.yaml"
    if not path.is_file():
        return []
    items = OmegaConf.load(path)
    if not isinstance(items, ListConfig) or not all(isinstance(o, str) for o in items):
        raise ValueError(f"{path}: expected a list of override strings (Hydra's overrides.yaml)")
    return [o for o in items if not is_run_control(override_key(o))]


def is_run_control(key: str) -> bool:
    """Whether an override of ``key`` says how a run was started, not what it trains: a key of
    ``RUN_CONTROL_KEYS`` or one of Hydra's own (``hydra.*``)."""
    return key in RUN_CONTROL_KEYS or key.startswith("hydra")


def train_command(stage: str, overrides: list[str], leave_out: tuple[str, ...] = ()) -> str:
    """``ceer-train stage=STAGE OVERRIDE ...``, shell-quoted, without the overrides of the keys
    ``leave_out``."""
    return shlex.join(["ceer-train", f"stage={stage}", *(o for o in overrides if override_key(o) not in leave_out)])


def run_saves(run: Path) -> dict[int, Path]:
    """The run's saves by iteration."""
    out = {}
    for p in Path(run).glob("model_*.pt"):
        m = CHECKPOINT_PATTERN.match(p.name)
        if m:
            out[int(m.group(1))] = p
    return out


def shipped_iterations(last: int, average_saves: int, every: int) -> list[int]:
    """The saves the shipped file is the mean of: the last one (``last``) and the
    ``average_saves - 1`` multiples of ``every`` before it, oldest first. A run's saves are the
    multiples of its save interval and its final iteration, so with 11 saves 50 apart a run of
    3,000 iterations ships the mean of 2500, 2550, ..., 2950 and 2999, one of 17,251 that of
    16750, ..., 17250."""
    if average_saves < 1 or every < 1:
        raise ValueError(f"ship.average_saves: {average_saves}, ship.every: {every}; expected positive counts")
    grid = [it for it in range(last - last % every, -1, -every) if it != last][: average_saves - 1]
    if len(grid) < average_saves - 1:
        raise ValueError(f"ship.average_saves: {average_saves} saves {every} iterations apart end at {last}; "
                         f"expected a run of at least {(average_saves - 1) * every} iterations")
    return sorted([last, *grid])


def shipped_state(run: Path, average_saves: int, every: int) -> tuple[dict, list[Path]]:
    """The state to ship and the saves it comes from: the latest save, or the mean of it and the
    saves before it (:func:`shipped_iterations`)."""
    saves = run_saves(run)
    if not saves:
        raise FileNotFoundError(f"{run}: no model_<it>.pt")
    paths = existing_saves(run, shipped_iterations(max(saves), max(1, average_saves), every),
                           "saves averaged by ship.average_saves")
    return (average_checkpoints(paths) if len(paths) > 1 else load_checkpoint(paths[0])), paths


def _read_json(path: Path, what: str):
    """The JSON value in ``path``; an unreadable file is an error naming it and ``what`` it should be."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: cannot read {what} ({e})") from e


def read_parent_card(path: Path) -> dict:
    """The card.json of a shipped checkpoint, checked for what a continuation's card takes from it."""
    card = _read_json(path, "a card.json")
    if not isinstance(card, dict):
        raise ValueError(f"{path}: expected a JSON object (a card.json written by ceer_rl.ship)")
    for name, kind in CARD_FIELDS.items():
        if not isinstance(card.get(name), kind) or isinstance(card.get(name), bool):
            raise ValueError(f"{path}: field '{name}' missing or of the wrong type (a card.json written by "
                             "ceer_rl.ship has it)")
    card["curve"] = read_curve_csv(Path(path).with_name("curve.csv"))
    return card


def read_curve_csv(path: Path) -> list[dict]:
    """The rows of a card's curve.csv, checked: the columns CURVE_FIELDS, numbers in every row."""
    try:
        rows = list(csv.DictReader(Path(path).read_text().splitlines()))
    except OSError as e:
        raise ValueError(f"{path}: cannot read the learning curve ({e})") from e
    out = []
    for k, row in enumerate(rows, start=2):
        try:
            out.append({f: (int if f in ("iteration", "env_steps") else float)(row[f]) for f in CURVE_FIELDS})
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"{path}: row {k}: expected numbers in the columns {', '.join(CURVE_FIELDS)}") from None
    return out


def read_results(path: Path) -> dict:
    """A ``ceer-eval tracking`` results.json, or one evaluation of ``ceer-eval scorecard``
    (``OUT/<name>.json``: ``{"evaluation": ..., "result": results}``)."""
    r = _read_json(path, "a results.json")
    if isinstance(r, dict) and set(r) >= {"evaluation", "result"}:
        r = r["result"]
    if not isinstance(r, dict) or "per_clip" not in r or "episodes" not in r:
        raise ValueError(f"{path}: expected the results.json of ceer-eval tracking (fields 'episodes', 'per_clip') "
                         "or a scorecard evaluation's file")
    return r


def read_scorecard(path: Path, out: Path) -> dict:
    """A ``ceer-eval scorecard`` result for the card: its checks, and its media as links relative to ``out``."""
    sc = _read_json(path, "a scorecard.json")
    if not isinstance(sc, dict) or not isinstance(sc.get("checks"), list) or not isinstance(sc.get("passed"), bool):
        raise ValueError(f"{path}: expected a scorecard.json written by ceer-eval scorecard (fields 'checks', "
                         "'passed')")
    for k, c in enumerate(sc["checks"]):
        if not isinstance(c, dict) or not {"check", "value", "bound", "ok"} <= set(c):
            raise ValueError(f"{path}: checks[{k}]: expected the fields check, value, bound, ok")
    media = []
    for f in (sc.get("media") or {}).get("files", []):
        if not Path(f).is_file():
            raise ValueError(f"{path}: media file {f} does not exist (run ceer-eval scorecard --media again)")
        media.append(os.path.relpath(Path(f).resolve(), Path(out).resolve()))
    return {"file": str(path), "command": sc.get("command", "ceer-eval scorecard"), "passed": sc["passed"],
            "checks": sc["checks"], "media": media}


def learning_curve(run: Path, iterations: int, steps_per_it: int, prior: dict | None, every: int = 50) -> tuple[
        list[dict], float]:
    """Rows of the curve every ``every`` iterations (and the last), and the total wall time (s)."""
    scalars = read_curve(run)
    coll, learn = scalars.get("collection_s", {}), scalars.get("learning_s", {})
    start = min(coll, default=0)
    total = float(prior["train_wall_s"]) if prior else 0.0
    wall = {}
    for it in sorted(i for i in coll if i < iterations):  # the log may run past the checkpoint
        total += coll[it] + learn.get(it, 0.0)
        wall[it] = total
    length, reward = scalars.get("mean_episode_length", {}), scalars.get("mean_reward", {})
    rows = [{"iteration": it, "wall_s": round(wall.get(it, float("nan")), 1), "env_steps": (it + 1) * steps_per_it,
             "mean_episode_length": round(length[it], 2), "mean_reward": round(reward.get(it, float("nan")), 3)}
            for it in sorted(i for i in length if i < iterations) if it % every == 0 or it == iterations - 1]
    before = [r for r in (prior or {}).get("curve", []) if r["iteration"] < start]
    return before + rows, total


def interface(cfg) -> dict:
    """What goes in and out of the policy: observation layout, actions, rates, joint order, gains."""
    env = make_env(cfg, num_envs=1)
    layout = env.observation_layout()
    actor_groups = list(runner_cfg(cfg)["obs_groups"]["actor"])
    return {
        "task": cfg.stage.task, "policy_hz": round(1.0 / env.step_dt),
        "physics_hz": round(env.decimation / env.step_dt),
        "actor_groups": actor_groups,
        "observation_layout": {g: layout[g] for g in actor_groups},
        "actor_input_dim": sum(layout[g][-1]["stop"] for g in actor_groups),
        "joint_names": list(JOINT_NAMES),
        "default_joint_pos_rad": [round(float(v), 4) for v in env.default_joint_pos],
        "action_scale_rad": [round(float(v), 4) for v in env.action_scale],
        "kp_nm_rad": [round(JOINT_DRIVES[j].kp, 2) for j in JOINT_NAMES],
        "kd_nms_rad": [round(JOINT_DRIVES[j].kd, 3) for j in JOINT_NAMES],
    }


def provenance() -> dict:
    """The git commit of the code and the versions of the packages that shipped a checkpoint."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                                cwd=Path(__file__).resolve().parent).stdout.strip()
        dirty = bool(subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                                    text=True, cwd=Path(__file__).resolve().parent).stdout.strip())
    except (OSError, subprocess.CalledProcessError):
        commit, dirty = "unknown (not a git checkout)", False
    versions = {}
    for p in PACKAGES:
        try:
            versions[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            versions[p] = "not installed"
    return {"git_commit": commit + (" (with uncommitted changes)" if dirty else ""), "packages": versions,
            "python": platform.python_version(),
            "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()} (no GPU)"}


def curve_csv(curve: list[dict]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=CURVE_FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: row[k] for k in CURVE_FIELDS} for row in curve)
    return buf.getvalue()


def pooled_evaluation(results: list[dict]) -> dict | None:
    """The evaluations pooled (``pool_results``), overall and per clip; None without any."""
    if not results:
        return None
    clips = list(dict.fromkeys(c for r in results for c in r.get("per_clip", {})))
    return {**pool_results(results),
            "per_clip": {c: pool_results([r["per_clip"][c] for r in results if c in r.get("per_clip", {})])
                         for c in clips}}


def _eval_row(name: str, r: dict, root: bool = False) -> str:
    lo, hi = r["fall_rate_ci95"]
    row = (f"| {name} | {r['episodes']:,} | {r['falls']} | {r['fall_rate']:.3f} ({lo:.3f}-{hi:.3f}) | "
           f"{r['ee_pos_rmse_m']:.4f} | {r['ee_rot_err_rad']:.3f} | {r['ee_jerk_rms']:.4g} | "
           f"{r['joint_rmse_rad']:.3f} | {r['ee_lost_rate']:.3f} |")
    return row + (f" {r['root_disp_err_m']:.3f} | {r['root_yaw_err_rad']:.3f} |" if root else "")


def card_markdown(card: dict) -> str:
    """CARD.md: at most about a hundred lines, the rest is in card.json and curve.csv."""
    i, pooled, p = card["interface"], card.get("pooled_eval"), card["provenance"]
    lines = [f"# {card['stage']} checkpoint ({i['task']})", "",
             f"Shipped {card['shipped']}: {card['shipped_from']}.", "", "## Interface", "",
             f"- Rates: policy {i['policy_hz']} Hz, physics {i['physics_hz']} Hz.",
             f"- Actor input: the groups {', '.join(f'`{g}`' for g in i['actor_groups'])} concatenated, "
             f"{i['actor_input_dim']} numbers; each term is scaled, then stacked newest first when it has a history.",
             "", "| group | term | indices | values x history | scale |", "|---|---|---|---|---:|"]
    for g in i["actor_groups"]:
        lines += [f"| {g} | {t['term']} | {t['start']}-{t['stop'] - 1} | {t['width']} x {t['history']} | "
                  f"{t['scale']:g} |" for t in i["observation_layout"][g]]
    lines += ["", "- Actions: 29 joint position offsets, target_j = default_j + scale_j * a_j (rad), tracked by the "
              "joints' PD drives (kp, kd and the per-joint scale and default pose are in card.json).",
              f"- Joint order: {', '.join(i['joint_names'])}.", "", "## Training", "",
              f"- {card['iterations']:,} iterations, {card['env_steps']:,} env steps, "
              f"{card['train_wall_s'] / 3600:.2f} h of collection and learning on {p['machine']}.",
              f"- Code: git commit `{p['git_commit']}`; Python {p['python']}; "
              + ", ".join(f"{k} {v}" for k, v in p["packages"].items()) + ".",
              f"- Reproduce: `{card['reproduce']}`.",
              f"- Continue: `{card['continue']}`.",
              "- Learning curve: `curve.csv`; the recipe: `config.yaml` (its `schedule` gives the phases)."]
    if card.get("onnx"):
        o = card["onnx"]
        lines += [f"- ONNX: `{o['file']}` ({o['size_bytes'] / 1e6:.2f} MB; inputs "
                  + ", ".join(f"`{k}` {v}" for k, v in o["inputs"].items())
                  + f"; onnxruntime equals torch to {o['max_abs_diff_vs_torch']:.1e}), its deployment contract in "
                  "its metadata (`ceer-deploy sim2sim --onnx` runs it); this folder "
                  f"{card.get('folder_bytes', 0) / 1e6:.2f} MB (no optimizer state: training from it starts a "
                  "fresh one)."]
    if pooled:
        root = pooled.get("root_frames", 0) > 0  # command files: the root against the command's (1 s)
        lines += ["", "## Evaluation", "", f"`{card['eval_command']}`, {pooled['evaluations']} runs pooled (every "
                  "frame of every episode; hands against their impedance targets; a fall: the pelvis height or "
                  "tilt left the reference's):", "",
                  "| clip | episodes | falls | fall rate (Wilson 95%) | EE position RMSE m | EE orientation error "
                  "rad | EE jerk RMS m/s^3 | joint RMSE rad | hand lost rate |"
                  + (" root displacement error m | root yaw error rad |" if root else ""),
                  "|---|---:|---:|---|---:|---:|---:|---:|---:|" + ("---:|---:|" if root else "")]
        lines += [_eval_row(c, r, root) for c, r in pooled["per_clip"].items()]
        lines.append(_eval_row("**all**", pooled, root))
    if card.get("scorecard"):
        sc = card["scorecard"]
        lines += ["", "## Acceptance", "", f"`{sc['command']}` ({'all pass' if sc['passed'] else 'not all pass'}; "
                  "the evaluations' numbers are in BENCHMARKS.md):", "", "| check | value | bound | |",
                  "|---|---:|---:|---|"]
        lines += [f"| {c['check']} | {c['value']:.4g} | {c['bound']:g} | {'pass' if c['ok'] else 'FAIL'} |"
                  for c in sc["checks"]]
        if sc["media"]:
            lines += ["", "Media (one episode under the default pushes): "
                      + ", ".join(f"[{Path(m).name}]({m})" for m in sc["media"]) + "."]
    return "\n".join(lines) + "\n"


def ship(run: Path, out: Path, evals: list[Path], parent_card: Path | None = None,
         eval_command: str | None = None, scorecard: Path | None = None) -> dict:
    """Ship the run's checkpoint (see the module docstring); returns the card."""
    run, out = Path(run), Path(out)
    cfg = load_run_config(run / "config.yaml")
    prior = read_parent_card(parent_card) if parent_card is not None else None
    ship_cfg = cfg.get("ship") or {}
    state, sources = shipped_state(run, int(ship_cfg.get("average_saves", 1)), int(ship_cfg.get("every", 50)))
    iterations = checkpoint_iteration(state) + 1
    steps_per_it = int(cfg.env.num_envs) * int(cfg.algo.num_steps_per_env)
    curve, wall = learning_curve(run, iterations, steps_per_it, prior)
    results = [read_results(e) for e in evals]
    its = averaged_from(state)
    overrides = run_overrides(run)
    train = train_command(cfg.stage.name, overrides)
    go_on = train_command(cfg.stage.name, overrides, leave_out=("max_iterations",))
    card = {
        "stage": cfg.stage.name, "iterations": iterations, "env_steps": iterations * steps_per_it,
        "train_wall_s": round(wall, 1), "shipped": dt.date.today().isoformat(),
        "shipped_from": (f"the mean of {len(its)} saves of `{run}` ({its[0]}-{its[-1]})" if its
                         else f"`{sources[-1]}`"),
        "interface": interface(cfg), "provenance": provenance(), "curve": curve,
        "pooled_eval": pooled_evaluation(results), "eval": results,
        "eval_command": eval_command or "ceer-eval tracking --policy " + str(out),
        "reproduce": f"{train} && python -m ceer_rl.ship --run {cfg.get('run_dir') or run} --out {out}",
        "continue": f"{go_on} resume_from={out / 'model.pt'} max_iterations=N",
    }
    if scorecard is not None:
        card["scorecard"] = read_scorecard(scorecard, out)
    student = cfg.stage.name == "student"
    if cfg.stage.name in LEAN_STAGES:
        state = {k: v for k, v in state.items() if k != "optimizer_state_dict"}
    if student:
        if "teacher_state_dict" in state:  # a save before the labelling teacher's state was trimmed
            state["teacher_state_dict"] = labelling_teacher_state(state["teacher_state_dict"])
    # every file is made in a staging folder beside ``out`` and moved in only when all of them are
    # (a bad results.json, a failed ONNX check or an oversized folder changes nothing in ``out``)
    stage = out.parent / f".{out.name}.staging"
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir(parents=True)
    try:
        atomic_torch_save(state, stage / "model.pt")
        copy_atomic(run / "config.yaml", stage / "config.yaml")
        if student:
            from ceer_rl.export import export_onnx

            exported = export_onnx(stage, stage / "policy.onnx")
            card["onnx"] = {"file": "policy.onnx", "size_bytes": (stage / "policy.onnx").stat().st_size,
                            "max_abs_diff_vs_torch": exported["max_abs_diff"],
                            "inputs": exported["metadata"]["inputs"], "outputs": exported["metadata"]["outputs"]}
        write_card(stage, card)
        if student:  # the card names the folder's size, which the card is part of: write it until it holds
            while (total := sum(f.stat().st_size for f in stage.iterdir() if f.is_file())) != card.get(
                    "folder_bytes"):
                card["folder_bytes"] = total
                write_card(stage, card)
            if total > STUDENT_MAX_BYTES:
                raise ValueError(f"{out}: {total / 1e6:.2f} MB, more than a shipped student's "
                                 f"{STUDENT_MAX_BYTES / 1e6:g} MB")
        out.mkdir(parents=True, exist_ok=True)
        for f in stage.iterdir():
            os.replace(f, out / f.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return card


def write_card(out: Path, card: dict) -> None:
    write_text_atomic(out / "curve.csv", curve_csv(card["curve"]))
    write_json_atomic(out / "card.json", {k: v for k, v in card.items() if k != "curve"})
    write_text_atomic(out / "CARD.md", card_markdown(card))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m ceer_rl.ship", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--eval", type=Path, nargs="*", default=[],
                        help="results.json files of ceer-eval tracking, or a scorecard's evaluation files")
    parser.add_argument("--eval-command", help="the ceer-eval command the results came from (for the card)")
    parser.add_argument("--parent-card", type=Path,
                        help="card.json of the shipped checkpoint the run was resumed from (its curve and wall "
                             "time come first)")
    parser.add_argument("--scorecard", type=Path,
                        help="scorecard.json of ceer-eval scorecard on this folder (the card gives its checks "
                             "and links its media)")
    args = parser.parse_args(argv)
    try:
        card = ship(args.run, args.out, args.eval, args.parent_card, args.eval_command, args.scorecard)
    except (ValueError, FileNotFoundError) as e:
        parser.exit(2, f"ship: {e}\n")
    print(f"shipped {card['shipped_from']} -> {args.out} ({card['iterations']} iterations)")


if __name__ == "__main__":
    main()
