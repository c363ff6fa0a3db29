"""``ceer-eval scorecard``: a shipped student's acceptance numbers, in one resumable command.

  ceer-eval scorecard --policy checkpoints/student [--episodes-per-clip 4] [--seed 0]
                      [--out eval_out/scorecard] [--benchmarks BENCHMARKS.md] [--media docs/media]

It runs these evaluations, each written to ``OUT/<name>.json`` (atomically) and skipped when that
file holds the same evaluation of the same checkpoint bytes (rerun the command after a kill and it goes on):

- ``unseen-off`` / ``unseen-default``: ``ceer-eval tracking`` on the clips the student never saw,
  the manifest's held-out floor clips and the ``eval_tasks`` folder (standing reaches, one-hand
  wiping and writing, two-hand holds with a squat), without pushes and under the default pushes;
- ``walking-off``: the command files of the held-out locomotion clips (manifest category
  ``WalkandRun``; written by ``ceer-motions commands``'s code into ``OUT/commands/``), played
  without pushes: the root commands alone walk and turn it;
- ``sim2sim-off`` / ``sim2sim-default`` / ``sim2sim-walking-off``: the same episodes in
  ``ceer-deploy sim2sim`` (1 kHz, sensor noise) on the student's ``policy.onnx``;
- with ``--media DIR``: one episode of the first ``eval_tasks`` clip under the default pushes,
  rendered to an MP4 and a plot in DIR (``ceer-eval tracking --video --plots``), at most 5 MB.

Each check (:data:`TARGETS`, :data:`AGREEMENT`) is then judged against its bound, printed as a
markdown report, written to ``OUT/scorecard.json`` and, with ``--benchmarks FILE``, into FILE
between the ``bench:scorecard:student`` markers.
"""

from __future__ import annotations

import functools
import json
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from ceer_envs.atomic import write_json_atomic
from ceer_envs.command import commands_from_clip, write_command_csv
from ceer_envs.mdp.motion_reference import default_manifest
from ceer_envs.motion.clip import load_motion
from ceer_envs.motion.manifest import read_manifest
from ceer_envs.motion.sources import library_dir
from ceer_rl.bench import write_benchmarks
from ceer_robots.assets import sha256_file

WALKING_CATEGORY = "WalkandRun"
EVAL_TASKS = "eval_tasks"
MEDIA_LIMIT_BYTES = 5 * 1024 * 1024


@dataclass(frozen=True)
class Evaluation:
    """One run of ``ceer-eval tracking`` (``loop`` "eval") or ``ceer-deploy sim2sim`` ("sim2sim")."""

    name: str
    loop: str
    pushes: str
    clips: tuple[str, ...] = ()  # motion files, or
    commands: tuple[str, ...] = ()  # command files
    episodes: int = 1
    seed: int = 0


@dataclass(frozen=True)
class Target:
    """A done-when line: ``metric`` of evaluation ``name`` at most ``bound``."""

    name: str
    metric: str
    bound: float
    line: str


TARGETS = (
    Target("unseen-off", "ee_pos_rmse_m", 0.040, "unseen clips, no pushes: eps_p <= 0.040 m"),
    Target("unseen-off", "ee_rot_err_rad", 0.30, "unseen clips, no pushes: eps_r <= 0.30 rad"),
    Target("unseen-off", "fall_rate", 0.02, "unseen clips, no pushes: falls <= 2%"),
    Target("unseen-default", "fall_rate", 0.08, "unseen clips, default pushes: falls <= 8%"),
    Target("unseen-default", "ee_pos_rmse_m", 0.05, "unseen clips, default pushes: eps_p <= 0.05 m"),
    Target("walking-off", "root_disp_err_m", 0.15, "root commands alone: root_disp_err <= 0.15 m"),
    Target("walking-off", "root_yaw_err_rad", 0.20, "root commands alone: root_yaw_err <= 0.2 rad"),
    Target("walking-off", "fall_rate", 0.05, "root commands alone: falls <= 5%"),
)

AGREEMENT = (("sim2sim-off", "unseen-off"), ("sim2sim-default", "unseen-default"),
             ("sim2sim-walking-off", "walking-off"))
"""(sim2sim, ceer-eval) pairs of the same episodes: eps_p and eps_r within ``RELATIVE_BOUND``, the
fall rate at most ``FALL_RATE_BOUND`` above."""
RELATIVE_BOUND = 0.20
FALL_RATE_BOUND = 0.10


def walking_clips(manifest: dict, lib: Path) -> list[Path]:
    """The manifest's held-out floor clips of the locomotion category."""
    return [lib / f"{c['id']}.npz" for c in manifest["clips"]
            if c["split"] == "held_out" and c.get("category") == WALKING_CATEGORY
            and c.get("scene", "floor") == "floor"]


def write_commands(clips: list[Path], out_dir: Path) -> list[Path]:
    """Each clip's command file (``ceer-motions commands``), ``out_dir/<clip>.csv``."""
    out = []
    for clip_path in clips:
        clip = load_motion(clip_path)
        path = out_dir / f"{clip_path.stem}.csv"
        write_command_csv(path, [i / clip.fps for i in range(clip.num_frames)], commands_from_clip(clip))
        out.append(path)
    return out


def plan(unseen: list[Path], walking: list[Path], out: Path, episodes_per_clip: int, seed: int) -> list[Evaluation]:
    """The evaluations (see the module docstring) of ``unseen`` clips and ``walking`` clips' commands."""
    if episodes_per_clip < 1:
        raise ValueError(f"--episodes-per-clip {episodes_per_clip}: expected at least 1")
    for what, paths in (("unseen", unseen), ("walking", walking)):
        if not paths:
            raise ValueError(f"scorecard: no {what} clips")
        missing = [str(p) for p in paths if not Path(p).is_file()]
        if missing:
            raise FileNotFoundError(f"scorecard: {len(missing)} {what} clips are not in the library (first: "
                                    f"{missing[0]}); run `make assets`")
    clips = tuple(str(p) for p in unseen)
    commands = tuple(str(p) for p in write_commands(walking, out / "commands"))
    n_clips, n_walk = len(clips) * episodes_per_clip, len(commands) * episodes_per_clip
    evals = []
    for loop, prefix in (("eval", "unseen"), ("sim2sim", "sim2sim")):
        for pushes in ("off", "default"):
            evals.append(Evaluation(f"{prefix}-{pushes}", loop, pushes, clips=clips, episodes=n_clips, seed=seed))
    evals.append(Evaluation("walking-off", "eval", "off", commands=commands, episodes=n_walk, seed=seed))
    evals.append(Evaluation("sim2sim-walking-off", "sim2sim", "off", commands=commands, episodes=n_walk, seed=seed))
    return evals


def student_onnx(policy: Path, out: Path, walker: Path | None = None) -> Path:
    """A shipped folder's ``policy.onnx`` (written with its ``model.pt`` by ``ceer_rl.ship``);
    for a run's save, the save exported into ``out``; with ``walker``, the gate of the student and
    the walker exported into ``out/gated.onnx`` (``ceer_rl.gate``)."""
    from ceer_rl.eval import resolve_policy
    from ceer_rl.export import export_onnx

    ckpt, _ = resolve_policy(Path(policy))
    if walker is not None:
        export_onnx(ckpt, out / "gated.onnx", walker)
        return out / "gated.onnx"
    shipped = ckpt.parent / "policy.onnx"
    if ckpt.name == "model.pt" and shipped.is_file():
        return shipped
    export_onnx(ckpt, out / "policy.onnx")
    return out / "policy.onnx"


def run_evaluation(e: Evaluation, policy: Path, onnx: Callable[[], Path], num_envs: int,
                   walker: Path | None = None) -> dict:
    from ceer_rl.eval import evaluate_tracking

    clips = [Path(p) for p in e.clips] or None
    commands = [Path(p) for p in e.commands] or None
    if e.loop == "eval":
        return evaluate_tracking(policy, clips, e.pushes, e.episodes, e.seed, num_envs, commands=commands,
                                 walker=walker)
    from ceer_rl.deploy.sim2sim import sim2sim

    return sim2sim(onnx(), clips, commands, e.pushes, e.episodes, e.seed)


def run_all(evals: list[Evaluation], policy: Path, out: Path, num_envs: int,
            log: Callable[[str], None] = lambda s: print(s, file=sys.stderr, flush=True),
            walker: Path | None = None) -> dict[str, dict]:
    """Every evaluation's result, from ``out/<name>.json`` where it holds the same evaluation of the
    same checkpoint (its path and its bytes: a checkpoint shipped again to the same folder is new)
    and the same walker (``walker``: the gate's, ``ceer_rl.gate``)."""
    from ceer_rl.eval import resolve_policy

    results = {}
    onnx = functools.cache(lambda: student_onnx(policy, out, walker))  # exported once, when a sim2sim runs
    checkpoint = sha256_file(resolve_policy(Path(policy))[0])
    gate = {} if walker is None else {"walker": str(walker), "walker_sha256": sha256_file(resolve_policy(walker)[0])}

    for i, e in enumerate(evals):
        path = out / f"{e.name}.json"
        spec = json.loads(json.dumps({**asdict(e), "policy": str(policy),  # as read back: lists, not tuples
                                      "checkpoint_sha256": checkpoint, **gate}))
        if path.is_file():
            saved = json.loads(path.read_text())
            if saved.get("evaluation") == spec:
                log(f"[scorecard] {i + 1}/{len(evals)} {e.name}: done before ({path})")
                results[e.name] = saved["result"]
                continue
        log(f"[scorecard] {i + 1}/{len(evals)} {e.name}: {e.loop}, pushes {e.pushes}, {e.episodes} episodes")
        result = run_evaluation(e, policy, onnx, num_envs, walker)
        write_json_atomic(path, {"evaluation": spec, "result": result})
        results[e.name] = result
    return results


def judge(results: dict[str, dict]) -> list[dict]:
    """Every target and agreement check over ``results`` (those whose evaluations ran)."""
    checks = []
    for t in TARGETS:
        if t.name in results:
            value = float(results[t.name][t.metric])
            checks.append({"check": t.line, "value": value, "bound": t.bound, "ok": value <= t.bound})
    for deploy, train in AGREEMENT:
        if deploy not in results or train not in results:
            continue
        d, r = results[deploy], results[train]
        for metric, label in (("ee_pos_rmse_m", "eps_p"), ("ee_rot_err_rad", "eps_r")):
            ratio = d[metric] / r[metric] if r[metric] > 0 else float("inf")
            checks.append({"check": f"{deploy} vs {train}: {label} ratio within 1 +- {RELATIVE_BOUND:g}",
                           "value": ratio, "bound": RELATIVE_BOUND, "ok": abs(ratio - 1.0) <= RELATIVE_BOUND})
        more = d["fall_rate"] - r["fall_rate"]
        checks.append({"check": f"{deploy} vs {train}: fall rate at most {FALL_RATE_BOUND:g} higher",
                       "value": more, "bound": FALL_RATE_BOUND, "ok": more <= FALL_RATE_BOUND})
    return checks


def make_media(policy: Path, clip: Path, media_dir: Path, seed: int, num_envs: int) -> dict:
    """One episode of ``clip`` under the default pushes: its MP4 and plot in ``media_dir`` (5 MB at most)."""
    from ceer_rl.eval import evaluate_tracking
    from ceer_rl.media import MediaRequest

    result = evaluate_tracking(policy, [clip], "default", 1, seed, num_envs,
                               media=MediaRequest(media_dir, media_dir, 1))
    files = [Path(p) for p in result["media"]["videos"] + result["media"]["plots"]]
    size = sum(p.stat().st_size for p in media_dir.rglob("*") if p.is_file())
    if size > MEDIA_LIMIT_BYTES:
        raise ValueError(f"--media {media_dir}: {size / 2**20:.2f} MB, expected at most "
                         f"{MEDIA_LIMIT_BYTES / 2**20:g} MB")
    return {"files": [str(p) for p in files], "bytes": size, "clip": str(clip), "pushes": "default", "seed": seed}


def format_scorecard(card: dict) -> str:
    cols = ("episodes", "ee_pos_rmse_m", "ee_rot_err_rad", "ee_jerk_rms", "root_disp_err_m", "root_yaw_err_rad",
            "fall_rate")
    lines = [f"Scorecard of `{card['policy']}` (`{card['command']}`)", "",
             "| evaluation | loop | pushes | " + " | ".join(cols) + " |", "|---|---|---|" + "---:|" * len(cols)]
    for name, r in card["results"].items():
        e = card["evaluations"][name]
        cells = [f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in cols]
        lines.append(f"| {name} | {e['loop']} | {e['pushes']} | " + " | ".join(cells) + " |")
    lines += ["", "| check | value | bound | |", "|---|---:|---:|---|"]
    lines += [f"| {c['check']} | {c['value']:.4g} | {c['bound']:g} | {'pass' if c['ok'] else 'FAIL'} |"
              for c in card["checks"]]
    if card.get("media"):
        lines += ["", f"media ({card['media']['bytes'] / 2**20:.2f} MB): " + ", ".join(card["media"]["files"])]
    return "\n".join(lines)


def scorecard(policy: Path, out: Path, episodes_per_clip: int = 4, seed: int = 0, num_envs: int = 16,
              unseen: list[Path] | None = None, walking: list[Path] | None = None,
              media_dir: Path | None = None, command: str = "ceer-eval scorecard",
              walker: Path | None = None) -> dict:
    """Run (or resume) the evaluations and judge them; see the module docstring. ``walker``: every
    evaluation runs the command gate of the student and this walker run (``ceer_rl.gate``)."""
    from ceer_rl.config import load_run_config
    from ceer_rl.eval import require_student, resolve_policy, split_clips

    ckpt, config = resolve_policy(Path(policy))
    require_student(ckpt, load_run_config(config), "scorecard")
    lib = library_dir()
    if unseen is None:
        tasks = sorted((lib / EVAL_TASKS).glob("*.npz"))
        if not tasks:
            raise FileNotFoundError(f"scorecard: no clips in {lib / EVAL_TASKS}; run `make assets`")
        unseen = split_clips("held_out") + tasks
    if walking is None:
        walking = walking_clips(read_manifest(default_manifest()), lib)
    evals = plan(list(unseen), list(walking), out, episodes_per_clip, seed)
    results = run_all(evals, Path(policy), out, num_envs, walker=walker)
    gate = {} if walker is None else {"walker": str(walker)}
    card = {"policy": str(policy), **gate, "command": command, "episodes_per_clip": episodes_per_clip, "seed": seed,
            "evaluations": {e.name: asdict(e) for e in evals}, "results": results, "checks": judge(results)}
    if media_dir is not None:
        clip = next((Path(p) for p in unseen if Path(p).parent.name == EVAL_TASKS), Path(unseen[0]))
        card["media"] = make_media(Path(policy), clip, media_dir, seed, num_envs)
    card["passed"] = all(c["ok"] for c in card["checks"])
    write_json_atomic(out / "scorecard.json", card)
    return card


def write_scorecard_benchmarks(card: dict, path: Path) -> None:
    write_benchmarks(["## " + format_scorecard(card)], path, stage="scorecard:student")
