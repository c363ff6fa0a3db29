"""Average the networks of a run's saves (weight averaging over checkpoints).

``python -m ceer_rl.average --run runs/teacher/NAME [NAME2 ...] --first 15000 --last 16000 [--every 50] --out DIR``
writes ``DIR/model_<last>.pt``: the actor's and the critic's floating-point tensors (weights,
observation normaliser, action std) averaged over the saves ``first, first + every, ..., last``
(of every run named, each save weighing the same), everything else (integer counters,
optimizer, adaptive bins, iteration) from the first run's last save. The first run's
``config.yaml`` is copied beside it, so ``ceer-eval tracking --policy DIR`` evaluates the
average like any run. ``ceer_rl.ship`` makes the shipped file this way when the recipe's
``ship.average_saves`` is above 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ceer_envs.atomic import copy_atomic
from ceer_rl.rsl_adapter import atomic_torch_save, average_checkpoints, save_path


def save_paths(run: Path, first: int, last: int, every: int) -> list[Path]:
    """The saves ``model_<it>.pt`` of ``run`` from ``first`` to ``last``, checked to exist."""
    if every <= 0 or first > last:
        raise ValueError(f"--first {first} --last {last} --every {every}: expected first <= last and every > 0")
    if (last - first) % every:
        raise ValueError(f"--last {last} is not --first {first} plus a multiple of --every {every}")
    return existing_saves(run, range(first, last + 1, every))


def existing_saves(run: Path, iterations, what: str = "saves") -> list[Path]:
    """The saves ``model_<it>.pt`` of ``run`` at ``iterations``, checked to exist (``what``: how the
    error calls them)."""
    paths = [save_path(run, it) for it in iterations]
    missing = [p.name for p in paths if not p.exists()]
    if missing:
        raise FileNotFoundError(f"{run}: {len(missing)} of {len(paths)} {what} are missing (first: {missing[0]})")
    return paths


def write_average(runs: Path | list[Path], first: int, last: int, every: int, out: Path) -> Path:
    """Average the saves of ``runs`` (one run folder or several) into ``out/model_<last>.pt``
    (written atomically) with the first run's config."""
    runs = [Path(runs)] if isinstance(runs, (str, Path)) else [Path(r) for r in runs]
    if not runs:
        raise ValueError("--run: expected at least one run folder")
    per_run = [save_paths(run, first, last, every) for run in runs]
    config = runs[0] / "config.yaml"
    if not config.exists():
        raise FileNotFoundError(f"{config}: the run's resolved config is needed beside the average")
    # everything but the networks comes from the first run's last save
    ckpt = average_checkpoints([p for paths in per_run for p in paths], base=len(per_run[0]) - 1)
    dst = save_path(out, last)
    atomic_torch_save(ckpt, dst)
    copy_atomic(config, Path(out) / "config.yaml")
    return dst


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ceer_rl.average", description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, nargs="+", required=True,
                    help="run folder(s) with model_<it>.pt; the first one's config.yaml goes beside the average")
    ap.add_argument("--first", type=int, required=True, help="first iteration averaged")
    ap.add_argument("--last", type=int, required=True, help="last iteration averaged")
    ap.add_argument("--every", type=int, default=50, help="iterations between the saves averaged")
    ap.add_argument("--out", type=Path, required=True, help="folder for model_<last>.pt and config.yaml")
    args = ap.parse_args(argv)
    try:
        dst = write_average(args.run, args.first, args.last, args.every, args.out)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    n = (args.last - args.first) // args.every + 1
    runs = ", ".join(str(r) for r in args.run)
    print(f"{dst}: the average of {n * len(args.run)} saves of {runs} ({args.first}-{args.last}, every {args.every})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
