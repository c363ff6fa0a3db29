"""Average the networks of a run's saves (weight averaging over checkpoints).

``python -m ceer_rl.average --run runs/teacher/NAME --first 15000 --last 16000 [--every 50] --out DIR``
writes ``DIR/model_<last>.pt``: the actor's and the critic's floating-point tensors (weights,
observation normaliser, action std) averaged over the saves ``first, first + every, ..., last``,
everything else (integer counters, optimizer, adaptive bins, ``iter``) from the last save, and
``averaged_from`` listing the iterations. The run's ``config.yaml`` is copied beside it, so
``ceer-eval tracking --policy DIR`` evaluates the average like any run. A fine-tuning run at a
small fixed learning rate wanders around one solution from save to save; the average sits nearer
its middle (BENCHMARKS.md, tenth session).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

from ceer_rl.rsl_adapter import atomic_torch_save
from ceer_rl.ship import copy_atomic

AVERAGED_NETWORKS = ("actor_state_dict", "critic_state_dict")


def save_paths(run: Path, first: int, last: int, every: int) -> list[Path]:
    """The saves ``model_<it>.pt`` of ``run`` from ``first`` to ``last``, checked to exist."""
    if every <= 0 or first > last:
        raise ValueError(f"--first {first} --last {last} --every {every}: expected first <= last and every > 0")
    if (last - first) % every:
        raise ValueError(f"--last {last} is not --first {first} plus a multiple of --every {every}")
    paths = [Path(run) / f"model_{it}.pt" for it in range(first, last + 1, every)]
    missing = [p.name for p in paths if not p.exists()]
    if missing:
        raise FileNotFoundError(f"{run}: {len(missing)} of {len(paths)} saves are missing (first: {missing[0]})")
    return paths


def average_checkpoints(paths: list[Path]) -> dict:
    """The last checkpoint of ``paths`` with its networks' float tensors averaged over all of them."""
    checkpoints = [torch.load(p, map_location="cpu", weights_only=False) for p in paths]
    out = dict(checkpoints[-1])
    for net in AVERAGED_NETWORKS:
        if net not in out:
            raise ValueError(f"{paths[-1]}: no {net} (a checkpoint of `ceer-train` is needed)")
        ref = out[net]
        for p, ck in zip(paths, checkpoints, strict=True):
            sd = ck.get(net, {})
            if sd.keys() != ref.keys() or any(sd[k].shape != ref[k].shape for k in ref):
                raise ValueError(f"{p}: {net} has other tensors or shapes than {paths[-1].name}; "
                                 "only saves of one run (one network layout) can be averaged")
        out[net] = {k: torch.stack([ck[net][k] for ck in checkpoints]).mean(0) if v.is_floating_point() else v
                    for k, v in ref.items()}
    out["averaged_from"] = [int(ck.get("iter", -1)) for ck in checkpoints]
    return out


def write_average(run: Path, first: int, last: int, every: int, out: Path) -> Path:
    """Average ``run``'s saves into ``out/model_<last>.pt`` (written atomically) with its config."""
    paths = save_paths(run, first, last, every)
    config = Path(run) / "config.yaml"
    if not config.exists():
        raise FileNotFoundError(f"{config}: the run's resolved config is needed beside the average")
    ckpt = average_checkpoints(paths)
    out.mkdir(parents=True, exist_ok=True)
    dst = out / f"model_{last}.pt"
    atomic_torch_save(ckpt, dst)
    copy_atomic(config, out / "config.yaml")
    return dst


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ceer_rl.average", description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, required=True, help="run folder with model_<it>.pt and config.yaml")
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
    print(f"{dst}: the average of {n} saves of {args.run} ({args.first}-{args.last}, every {args.every})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
