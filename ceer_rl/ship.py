"""Ship a trained checkpoint with its card: ``python -m ceer_rl.ship --run RUN --out checkpoints/NAME``.

Copies the run's latest ``model_<it>.pt`` to ``OUT/model.pt`` and its resolved
``config.yaml`` beside it (``ceer-eval --policy OUT`` reads both), and writes
``OUT/CARD.md`` and ``OUT/card.json``: config, iterations, env steps, wall time,
machine, the learning curve from the TensorBoard log (with ``--parent RUN``: also the logs
of the runs it continues; with ``--parent-card CARD.json``: the card of the shipped checkpoint
it was resumed from, when those runs are not on this machine), evaluation results
(``--eval results.json ...``), and the commands that reproduce and continue it.
``--checkpoint`` may name an average of the run's saves (``python -m ceer_rl.average``): the
card then lists the saves averaged and ends its commands with the average's.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import shutil
from pathlib import Path

import torch
from omegaconf import OmegaConf

from ceer_rl.eval import markdown_table
from ceer_rl.rsl_adapter import latest_checkpoint

CURVE_TAGS = ("Train/mean_episode_length", "Train/mean_reward", "Perf/collection_time", "Perf/learning_time")


def read_scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run), size_guidance={"scalars": 0})
    acc.Reload()
    tags = set(acc.Tags().get("scalars", []))
    return {t: [(e.step, e.value) for e in acc.Scalars(t)] for t in CURVE_TAGS if t in tags}


def copy_atomic(src: Path, dst: Path) -> None:
    """Copy ``src`` to a temporary beside ``dst``, then rename it over ``dst``."""
    tmp = dst.with_name(f".{dst.name}.tmp")
    shutil.copyfile(src, tmp)
    os.replace(tmp, dst)


def _write_text_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _log_starts(logs: list[dict]) -> list[int]:
    """The first logged iteration of each run's log (0 for an empty log)."""
    return [min((it for series in log.values() for it, _ in series), default=0) for log in logs]


def lineage_scalars(runs: list[Path]) -> dict[str, list[tuple[int, float]]]:
    """Scalars of a run continued from others (``runs`` oldest first, e.g. a fine-tuning run
    started with ``resume_from`` a checkpoint of its parent): each run's log counts up to the
    iteration where the next run's log begins."""
    logs = [read_scalars(r) for r in runs]
    return _merge_lineage(logs, _log_starts(logs))


def _merge_lineage(logs: list[dict], starts: list[int]) -> dict[str, list[tuple[int, float]]]:
    merged: dict[str, list[tuple[int, float]]] = {}
    for k, log in enumerate(logs):
        until = starts[k + 1] if k + 1 < len(logs) else float("inf")
        for tag, series in log.items():
            merged.setdefault(tag, []).extend((it, v) for it, v in series if it < until)
    return merged


def _shell_word(s: str) -> str:
    return f'"{s}"' if any(c in s for c in "[]{},*?$ ") else s


def reproduce_commands(runs: list[Path], starts: list[int], iterations: int,
                       first_resume: str | None = None) -> list[str]:
    """The ``ceer-train`` commands that remake a lineage (``runs`` oldest first, ``starts``
    the first logged iteration of each; the last one ends after ``iterations``): each run's
    own Hydra overrides (``.hydra/overrides.yaml``), its ``max_iterations`` set to where the
    next run took over, and a continued run's ``resume_from`` pointed at the parent checkpoint
    it started from. (A ``resume_from`` of a shipped ``checkpoints/...`` file would name
    whatever is shipped there now: ``first_resume`` replaces the oldest run's, e.g. with the
    run checkpoint a parent card was shipped from.)"""
    out = []
    for k, run in enumerate(runs):
        path = run / ".hydra" / "overrides.yaml"
        if path.is_file():
            overrides = [str(o) for o in OmegaConf.load(path)]
        else:  # a run made without Hydra's command line
            cfg = OmegaConf.load(run / "config.yaml")
            overrides = [f"stage={cfg.stage.name}", f"run_name={cfg.run_name}"]
        overrides = [o for o in overrides if not o.startswith("max_iterations=")]
        start_from = first_resume if k == 0 else str(runs[k - 1] / f"model_{starts[k] - 1}.pt")
        if start_from is not None:  # else the oldest run keeps its own resume_from, if it had one
            overrides = [o for o in overrides if not o.startswith("resume_from=")]
            overrides.append(f"resume_from={start_from}")
        end = starts[k + 1] if k + 1 < len(runs) else iterations
        out.append(" ".join(["ceer-train", *map(_shell_word, overrides), f"max_iterations={end}"]))
    return out


def average_command(run: Path, ckpt: Path, state: dict) -> str | None:
    """The ``python -m ceer_rl.average`` command that remakes ``ckpt`` from ``run``'s saves when
    it is an average (its ``averaged_from``: evenly spaced iterations, the last one its own);
    None for a plain save."""
    its = state.get("averaged_from")
    if its is None:
        return None
    runs = list(dict.fromkeys(state.get("averaged_runs", [])))
    if len(runs) > 1:
        raise ValueError(f"{ckpt}: averaged over the saves of {len(runs)} runs ({', '.join(runs)}); "
                         "only the average of one run's saves can be shipped (its card has one lineage)")
    steps = {b - a for a, b in zip(its, its[1:], strict=False)}
    if not its or len(steps) > 1 or (steps and min(steps) <= 0) or its[-1] != int(state["iter"]):
        raise ValueError(f"{ckpt}: averaged_from {its} is not an evenly spaced range ending at its iteration "
                         f"{state['iter']} (a file written by `python -m ceer_rl.average` has one)")
    every = steps.pop() if steps else 50
    return (f"python -m ceer_rl.average --run {run} --first {its[0]} --last {its[-1]} --every {every} "
            f"--out {ckpt.parent}")


CURVE_ROW_FIELDS = ("iteration", "wall_s", "env_steps", "mean_episode_length", "mean_reward")
CARD_FIELDS = {"checkpoint": str, "iterations": int, "train_wall_s": (int, float), "curve": list, "reproduce": list}


NO_PARENT_CARD = {"checkpoint": None, "train_wall_s": 0.0, "curve": [], "reproduce": []}


def read_parent_card(path: Path) -> dict:
    """The card.json of a shipped checkpoint, checked for what a continuation's card takes from it."""
    try:
        card = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: cannot read a card.json ({e})") from e
    if not isinstance(card, dict):
        raise ValueError(f"{path}: expected a JSON object (a card.json written by ceer_rl.ship)")
    for field, kind in CARD_FIELDS.items():
        if not isinstance(card.get(field), kind) or isinstance(card.get(field), bool):
            raise ValueError(f"{path}: field '{field}' missing or not {getattr(kind, '__name__', 'a number')} "
                             f"(a card.json written by ceer_rl.ship has it)")
    if not all(isinstance(c, str) for c in card["reproduce"]):
        raise ValueError(f"{path}: field 'reproduce' must be a list of command strings")
    for k, row in enumerate(card["curve"]):
        if not (isinstance(row, dict) and isinstance(row.get("iteration"), int)
                and all(isinstance(row.get(f), (int, float)) for f in CURVE_ROW_FIELDS)):
            raise ValueError(f"{path}: field 'curve' row {k}: expected numbers {', '.join(CURVE_ROW_FIELDS)} "
                             f"and an integer 'iteration'")
    return card


def ship(run: Path, out: Path, evals: list[Path], every: int = 50, notes: Path | None = None,
         checkpoint: Path | None = None, parents: list[Path] = (), parent_card: Path | None = None) -> dict:
    """Copy the run's latest checkpoint (or ``checkpoint``) and config to ``out`` with CARD.md
    and card.json; ``notes``: a markdown file put into the card under its header (history, status);
    ``parents``: the runs this one continues (oldest first), whose logs give the curve and wall
    time before it; ``parent_card``: the card.json of the shipped checkpoint the oldest of them
    was resumed from, whose curve, wall time and commands come before theirs."""
    # no parent card: an empty one (nothing before the run's own log)
    prior = read_parent_card(parent_card) if parent_card is not None else NO_PARENT_CARD
    ckpt = Path(checkpoint) if checkpoint is not None else latest_checkpoint(run)
    if ckpt is None or not ckpt.is_file():
        raise FileNotFoundError(f"{checkpoint or run}: no model_<it>.pt")
    cfg = OmegaConf.load(run / "config.yaml")
    state = torch.load(ckpt, map_location="cpu", weights_only=False)
    iterations = int(state["iter"]) + 1
    lineage = [*map(Path, parents), run]
    logs = [read_scalars(r) for r in lineage]  # read once: the curve and the commands' iterations
    starts = _log_starts(logs)
    if parent_card is not None and starts[0] != prior["iterations"]:
        raise ValueError(f"{parent_card}: it ends after iteration {prior['iterations']} but {lineage[0]}'s log "
                         f"starts at {starts[0]}: not a run resumed from that checkpoint")
    scalars = _merge_lineage(logs, starts)
    coll = dict(scalars.get("Perf/collection_time", []))
    learn = dict(scalars.get("Perf/learning_time", []))
    wall = {}
    total = float(prior["train_wall_s"])
    for it in sorted(i for i in coll if i < iterations):  # the log may run past the checkpoint
        total += coll[it] + learn.get(it, 0.0)
        wall[it] = total
    steps_per_it = int(cfg.env.num_envs) * int(cfg.algo.num_steps_per_env)
    length = dict(scalars.get("Train/mean_episode_length", []))
    reward = dict(scalars.get("Train/mean_reward", []))
    curve = [{"iteration": it, "wall_s": round(wall.get(it, float("nan")), 1), "env_steps": (it + 1) * steps_per_it,
              "mean_episode_length": round(length[it], 2), "mean_reward": round(reward.get(it, float("nan")), 3)}
             for it in sorted(i for i in length if i < iterations) if it % every == 0 or it == iterations - 1]
    curve = [row for row in prior["curve"] if row["iteration"] < starts[0]] + curve
    averaging = average_command(run, ckpt, state)
    results = [json.loads(Path(e).read_text()) for e in evals]
    card = {
        "checkpoint": str(ckpt), "iterations": iterations, "env_steps": iterations * steps_per_it,
        "train_wall_s": round(total, 1), "stage": cfg.stage.name, "task": cfg.stage.task,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()} (no GPU)",
        "shipped": dt.date.today().isoformat(), "curve": curve, "eval": results,
        "reproduce": [*prior["reproduce"], *reproduce_commands(lineage, starts, iterations, prior["checkpoint"]),
                      *([averaging] if averaging else [])],
        "continue": f"ceer-train stage={cfg.stage.name} resume_from={out / 'model.pt'} max_iterations=N",
    }
    averaged = ""
    if averaging:
        card["averaged_from"] = its = [int(i) for i in state["averaged_from"]]
        averaged = f" (the mean of {len(its)} saves, {its[0]}-{its[-1]})"
    lines = [
        f"# {cfg.stage.name} checkpoint ({cfg.stage.task})", "",
        f"- iterations: {iterations} ({card['env_steps']:,} env steps, {steps_per_it:,} per iteration)",
        f"- training wall time (collection + learning): {total / 3600:.2f} h",
        f"- machine: {card['machine']}", f"- shipped: {card['shipped']} from `{ckpt}`{averaged}",
        "- config: `config.yaml` beside this card (the run's resolved Hydra config)",
        "- reproduce, in order:", *[f"  {k + 1}. `{c}`" for k, c in enumerate(card["reproduce"])],
        f"- continue training: `{card['continue']}`", "",
    ]
    if notes is not None:
        lines += [Path(notes).read_text().strip(), ""]
    lines += [
        "## Learning curve", "", "| iteration | wall s | env steps | mean episode length | mean reward |",
        "|---:|---:|---:|---:|---:|",
    ]
    lines += [f"| {c['iteration']} | {c['wall_s']} | {c['env_steps']:,} | {c['mean_episode_length']} | "
              f"{c['mean_reward']} |" for c in curve]
    for r in results:
        lines += ["", f"## Evaluation: `ceer-eval tracking --pushes {r['pushes']}` ({r['episodes']} episodes, "
                  f"seed {r['seed']})", "", markdown_table(r)]
    # the files are written only once the card is made, so a bad results.json changes none of them
    out.mkdir(parents=True, exist_ok=True)
    copy_atomic(ckpt, out / "model.pt")
    copy_atomic(run / "config.yaml", out / "config.yaml")
    _write_text_atomic(out / "card.json", json.dumps(card, indent=1))
    _write_text_atomic(out / "CARD.md", "\n".join(lines) + "\n")
    return card


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m ceer_rl.ship", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--eval", type=Path, nargs="*", default=[], help="results.json files of ceer-eval")
    parser.add_argument("--every", type=int, default=50, help="learning-curve rows every N iterations")
    parser.add_argument("--notes", type=Path, help="markdown put into CARD.md (history, status)")
    parser.add_argument("--checkpoint", type=Path,
                        help="a model_<it>.pt of the run, or an average of its saves (default: the latest save)")
    parser.add_argument("--parent", type=Path, action="append", default=[],
                        help="a run this one continues (resume_from); repeat, oldest first")
    parser.add_argument("--parent-card", type=Path,
                        help="card.json of the shipped checkpoint the oldest run was resumed from "
                             "(its curve, wall time and commands come first)")
    args = parser.parse_args(argv)
    try:
        card = ship(args.run, args.out, args.eval, args.every, args.notes, args.checkpoint, args.parent,
                    args.parent_card)
    except ValueError as e:
        parser.exit(2, f"ship: {e}\n")
    print(f"shipped {card['checkpoint']} -> {args.out} ({card['iterations']} iterations)")


if __name__ == "__main__":
    main()
