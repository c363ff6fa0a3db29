"""``ceer-eval``: evaluate policies on the CEER tasks.

  ceer-eval tracking --policy PATH --motions PATH... [--pushes off|default|springs|kicks]
                     [--episodes N] [--seed S] [--out DIR] [--num-envs N]
  ceer-eval tracking --policy PATH --split held_out ...   (the manifest's floor clips of a split)
  ceer-eval tracking --policy STUDENT --commands FILE.csv... [--pushes off|kicks] ...
                                                          (command files played to a student)
  ceer-eval tracking ... [--video DIR [--video-episodes N]] [--plots DIR]   (MP4s and PNGs of the episodes)
  ceer-eval tracking ... --playback-rate R               (the clips slowed down, as a curriculum phase's)
  ceer-eval tracking --policy STUDENT (--commands FILE.csv... | --motions ...) --walker WALKER ...
                                                          (the student gated with a walker: ceer_rl.gate)
  ceer-eval tracking --policy STUDENT ... --true-groups privileged [ref_joints]
                                                          (its policy on the true groups)
  ceer-eval table1 --runs RUN... [--split held_out | --motions PATH...] [--episodes N] [--out DIR]
                                                          (Table I: each run with and without pushes)
  ceer-eval estimators --policy STUDENT [--split held_out | --motions PATH...] [--pushes P] [--out DIR]
                     [--driver POLICY]
                                                          (f_q's and f_p's normalised errors on clips)
  ceer-eval fit-estimator --policy STUDENT [--imu-readings H...] [--noise on|off] [--out DIR]
                                                          (f_p's inputs fitted offline: ceer_rl.estimator_fit)
  ceer-eval scorecard --policy STUDENT [--episodes-per-clip N] [--out DIR] [--benchmarks FILE] [--media DIR]
                      [--walker WALKER]
                                                          (the student's acceptance numbers, ceer_rl.scorecard)
  ceer-eval compare --policies PATH... [--split held_out | --motions PATH...] [--pushes P]
                    [--seeds S...] [--episodes N] [--num-envs N] [--out DIR] [--true-groups GROUP...]
                                                          (policies on the same episodes, seeds pooled;
                                                           resumable: ceer_rl.compare)
  ceer-eval bins --policy PATH [--top N] [--out DIR]       (where a run starts its episodes)
  ceer-eval gait --policy WALKER [--commands VX,VY,YAW_RATE...] [--seconds T] [--out DIR]
                                                          (a walker on held commands: ceer_rl.gait_report)
  ceer-eval pull --policy PATH --motions CLIP [--point torso|left_hand|right_hand] [--force-n F]
                 [--on-s T0] [--off-s T1] [--directions K] [--per-direction M] [--out DIR]
                                                          (a known push: falls per direction)

``--policy``: a checkpoint file (``model_*.pt``) or a folder holding ``model.pt`` (or
the latest ``model_<it>.pt``) and the run's ``config.yaml``. ``--motions``: clips or
folders of clips, any npz in the format (not only the library's); ``--split train|held_out``
instead: the floor clips of that split in ``motion_data/manifest.yaml`` (fetched and
retargeted into the library by ``make assets``). ``--episodes``:
rollouts in total, spread over the clips in turn, each from the clip's start to its
end or a fall. The episodes run in the tracking task's evaluation variant
(``ceer_envs.tasks.track_eval``): no observation noise, no randomisation, the training's hand
and foot deviation terminations off (a stray hand counts in ``ee_lost_rate``: a hand > 0.4 m
from its target), and a fall (the pelvis height or tilt off the reference's, or an unstable
simulation) the only early end. ``--pushes default``: the evaluation's fixed spring forces and
pelvis kicks, whatever a run trained with; ``springs`` or ``kicks``: only one of them; ``off``:
neither. Each episode's end reason is counted in ``ends``; each fall is listed in ``falls``
with what pushed the robot in the 1.5 s before it (peak spring force per point, the last kick),
``fall_causes`` counts them by cause and ``falls_pelvis`` by whether the pelvis sank below the
reference's height or stayed above a reference that went down.
``--commands``: EE-root command files (``ceer_envs.command``; ``ceer-motions commands CLIP`` writes
one) played to a student or a walker (``stage=walker``, in the student's task), each from a standing
start; its hands are judged against the file's targets, its root against the file's root part, and a
fall against the file's pelvis height.
``--video DIR``: an MP4 of each episode (or of the first ``--video-episodes``), rendered offscreen
with the commanded hand targets, the impedance targets and the spring forces drawn, beside its
trajectory file; ``--plots DIR``: a PNG of each episode (``ceer_rl.media``).
Prints a markdown table; writes ``DIR/results.json`` atomically.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf, open_dict

from ceer_envs.atomic import write_json_atomic
from ceer_envs.command import (
    COLUMNS,
    hand_targets_w,
    read_command_csv,
    resample_commands,
    standing_start_height_m,
)
from ceer_envs.mdp.gait import GAIT_CLOCK
from ceer_envs.mdp.motion_reference import default_manifest
from ceer_envs.motion.manifest import SPLITS, clip_paths, read_manifest
from ceer_envs.tasks import track_eval as te
from ceer_envs.tasks.track_eval import hand_rot_errors_rad
from ceer_rl.config import load_run_config, make_env, runner_cfg, task_of, to_dict
from ceer_rl.gate import GatedPolicy, require_same_proprio, with_walker_clock
from ceer_rl.media import EpisodeMedia, MediaRequest, write_media
from ceer_rl.metrics import EpisodeTrace, markdown_table, summarize_by_clip
from ceer_rl.rsl_adapter import latest_checkpoint, load_policy
from ceer_rl.student import ESTIMATOR_INPUTS

TRACKING_TASKS = ("CEER/G1Track-v0", "CEER/G1EERoot-v0")
COMMAND_TASKS = ("CEER/G1Walk-v0",)
"""Tasks without clips whose policies read only ``proprio`` and ``command_ee`` (the walker): they are
evaluated in the student's task, ``STUDENT_TASK``, with their own ``proprio`` settings."""
STUDENT_TASK = "CEER/G1EERoot-v0"
ROOT_COMMAND = [COLUMNS.index(c) for c in ("root_x", "root_y", "root_yaw")]
"""The command's root motion (``ceer_envs.command``): what root tracking is measured against."""
PUSH_MODES = te.PUSH_MODES
TRUE_GROUPS = tuple(ESTIMATOR_INPUTS)
TRUE_GROUPS_HELP = ("a student's policy reads these estimated groups true, as the teacher does (how far it "
                    "has adapted to its estimates; not an upper bound: it was trained on the estimates)")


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


def load_tracking_run(policy: Path) -> tuple[Path, DictConfig]:
    """(checkpoint, run config) of a policy of the tracking task."""
    ckpt, config_path = resolve_policy(policy)
    cfg = load_run_config(config_path)
    if cfg.stage.task in COMMAND_TASKS:
        return ckpt, in_student_task(cfg)
    if cfg.stage.task not in TRACKING_TASKS:
        raise ValueError(f"{config_path}: stage.task is {cfg.stage.task}; `ceer-eval` needs one of "
                         f"{', '.join(TRACKING_TASKS + COMMAND_TASKS)}")
    return ckpt, cfg


def in_student_task(cfg: DictConfig) -> DictConfig:
    """The run config of a ``COMMAND_TASKS`` policy moved to ``STUDENT_TASK``: its default settings
    but for the run's own observation settings, so that ``proprio`` and ``command_ee`` are laid out
    as the policy read them in training (both tasks build ``proprio`` with ``proprio_group``)."""
    out = cfg.copy()
    with open_dict(out):
        out.stage.task = STUDENT_TASK
        out.task = OmegaConf.create({"observations": to_dict(cfg.task)["observations"]})
    return out


def make_eval_env(cfg: DictConfig, motions: list[Path], pushes: str, num_envs: int, seed: int,
                  playback_rate: float = 1.0):
    """The evaluation variant of the run's task on ``motions`` (``ceer_envs.tasks.track_eval``)."""
    return make_env(cfg, num_envs=num_envs, seed=seed,
                    task=te.evaluation_task(task_of(cfg), motions, pushes, playback_rate))


COMMAND_PUSHES = ("off", "kicks")
"""The pushes a command file plays with: the springs' anchors are a clip's hands, which a command
file does not have."""
POLICY_HZ = 50.0


def standing_clip(root_z_m: np.ndarray, name: str, fps: float = POLICY_HZ):
    """A clip of the G1 standing in its default pose at the origin, its pelvis at the heights
    ``root_z_m`` (one per frame): where a commanded episode starts, and the height a fall is
    judged against. It does not walk; the commands do."""
    from ceer_envs.motion import G1Kinematics
    from ceer_robots.g1 import G1Options, compile_g1
    from ceer_robots.g1.model import STAND_KEY

    stand = compile_g1(G1Options(visual=False)).key(STAND_KEY).qpos
    k = len(root_z_m)
    root = np.tile(stand[0:3], (k, 1))
    root[:, 2] = root_z_m
    return G1Kinematics.shared().clip_from_root_and_joints(fps, root, np.tile(stand[3:7], (k, 1)),
                                                           np.tile(stand[7:], (k, 1)), name=name)


def standing_height_m() -> float:
    """The pelvis height of the G1's standing keyframe (m)."""
    from ceer_robots.g1 import G1Options, compile_g1
    from ceer_robots.g1.model import STAND_KEY

    return float(compile_g1(G1Options(visual=False)).key(STAND_KEY).qpos[2])


def command_clips(paths: list[Path], out_dir: Path) -> dict[str, np.ndarray]:
    """For each command file (``ceer_envs.command`` CSV): its commands at the policy rate, keyed by
    the file's stem, and, written to ``out_dir``, its :func:`standing_clip` at the commands' root
    height (eased from the standing height over ``ceer_envs.command.COMMAND_START_S``)."""
    from ceer_envs.motion import save_motion

    stand_z = standing_height_m()
    rows_by_name: dict[str, np.ndarray] = {}
    for path in paths:
        t, commands = read_command_csv(path)
        rows = resample_commands(t, commands, POLICY_HZ)
        if len(rows) < 2 or path.stem in rows_by_name:
            raise ValueError(f"--commands {path}: " + ("fewer than 2 rows 0.02 s apart" if len(rows) < 2
                                                       else f"another file is also named {path.stem}"))
        clip = standing_clip(standing_start_height_m(rows[:, 2], stand_z, POLICY_HZ), path.stem)
        save_motion(clip, out_dir / f"{path.stem}.npz")
        rows_by_name[path.stem] = rows
    return rows_by_name


def require_student(ckpt: Path, cfg: DictConfig, what: str) -> None:
    """Refuse a policy whose actor reads more than ``proprio`` and ``command_ee`` (and a walker's
    gait clock, the time) for ``what``."""
    reads = runner_cfg(cfg)["obs_groups"]["actor"]
    if not set(reads) <= {"proprio", "command_ee", GAIT_CLOCK}:
        raise ValueError(f"{what}: {ckpt} reads {reads}; commands drive a policy that reads only "
                         "proprio and command_ee (a student; a walker also the gait clock)")


def evaluate_tracking(policy: Path, motions: list[Path] | None = None, pushes: str = "default",
                      episodes: int = 20, seed: int = 0, num_envs: int = 16,
                      commands: list[Path] | None = None, media: MediaRequest | None = None,
                      true_groups: tuple[str, ...] = (), playback_rate: float = 1.0,
                      walker: Path | None = None) -> dict:
    """Play ``motions`` (their reference's commands) or ``commands`` (command files, to a policy
    that reads only ``proprio`` and ``command_ee``) through the policy; see the module docstring.
    ``true_groups``: a student's estimated groups its policy reads true (``--true-groups``);
    ``playback_rate``: the clips' speed (``--playback-rate``; clips only); ``walker``: a walker run
    the policy hands the commands' travel to (``--walker``, ``ceer_rl.gate``)."""
    if (motions is None) == (commands is None):
        raise ValueError("evaluate_tracking: give either motions or commands")
    if commands is None:
        result = _evaluate(policy, list(motions), pushes, episodes, seed, num_envs, None, media, true_groups,
                           playback_rate, walker)
        if playback_rate != 1.0:
            result["playback_rate"] = playback_rate
        return result
    if playback_rate != 1.0:
        raise ValueError(f"--playback-rate {playback_rate} with --commands: a command file plays at its own "
                         "rate; slow down clips (--motions, --split) instead")
    ckpt, cfg = load_tracking_run(policy)
    require_student(ckpt, cfg, "--commands")
    if pushes not in COMMAND_PUSHES:
        raise ValueError(f"--commands with --pushes {pushes}: a command file plays with "
                         f"{' or '.join(COMMAND_PUSHES)} (the spring forces' anchors are a clip's hands)")
    with tempfile.TemporaryDirectory(prefix="ceer-commands-") as tmp:
        rows = command_clips(list(commands), Path(tmp))
        result = _evaluate(policy, sorted(Path(tmp).glob("*.npz")), pushes, episodes, seed, num_envs, rows, media,
                           true_groups, walker=walker)
    result["motions"], result["commands"] = [], [str(c) for c in commands]
    return result


def load_walker_run(walker: Path, student: tuple[Path, DictConfig]) -> tuple[Path, DictConfig]:
    """(checkpoint, run config in the student's task) of the walker a gate hands travel to; refuses a
    policy that is not a walker or whose ``proprio`` differs from the student's."""
    _, config_path = resolve_policy(walker)
    task = load_run_config(config_path).stage.task
    if task not in COMMAND_TASKS:
        raise ValueError(f"--walker {walker}: {config_path} is a {task} run; "
                         f"expected a walker ({', '.join(COMMAND_TASKS)}, `ceer-train stage=walker`)")
    run = load_tracking_run(walker)
    require_same_proprio(student, run)
    return run


def gate_runs(ckpt: Path, cfg: DictConfig, walker: Path | None) -> tuple[DictConfig, tuple[Path, DictConfig] | None]:
    """The student's run config an evaluation builds its env from, and the walker run of ``walker``
    (None without one): with a walker that reads a gait clock, the student's env gives it the clock
    (``ceer_rl.gate.with_walker_clock``)."""
    if walker is None:
        return cfg, None
    walker_run = load_walker_run(walker, (ckpt, cfg))
    return with_walker_clock(cfg, walker_run[1]), walker_run


def load_controller(ckpt: Path, cfg: DictConfig, env, true_groups: tuple[str, ...] = (),
                    walker_run: tuple[Path, DictConfig] | None = None):
    """The policy of ``ckpt``, or with ``walker_run`` (:func:`gate_runs`) the command gate of it and
    the walker (``ceer_rl.gate.GatedPolicy``)."""
    act = load_policy(ckpt, env, runner_cfg(cfg), tuple(true_groups))
    if walker_run is None:
        return act
    w_ckpt, w_cfg = walker_run
    return GatedPolicy(act, load_policy(w_ckpt, env, runner_cfg(w_cfg)))


def _evaluate(policy: Path, motions: list[Path], pushes: str, episodes: int, seed: int, num_envs: int,
              command_rows: dict[str, np.ndarray] | None, media: MediaRequest | None = None,
              true_groups: tuple[str, ...] = (), playback_rate: float = 1.0, walker: Path | None = None) -> dict:
    ckpt, cfg = load_tracking_run(policy)
    cfg, walker_run = gate_runs(ckpt, cfg, walker)
    n = max(1, min(num_envs, episodes))
    env = make_eval_env(cfg, motions, pushes, n, seed, playback_rate)
    names = te.clip_names(env)
    te.play_clips(env, [i % len(names) for i in range(episodes)])
    env.reset(seed=seed)
    act = load_controller(ckpt, cfg, env, tuple(true_groups), walker_run)

    traces = [EpisodeTrace(clip=names[i % len(names)], dt=env.step_dt) for i in range(episodes)]
    recorded = [EpisodeMedia() for _ in range(episodes)] if media else None
    done_episodes = 0
    t0 = time.perf_counter()
    def file_commands(live: np.ndarray, command: np.ndarray, ahead: int) -> np.ndarray:
        """The command files' rows ``ahead`` of each live episode's recorded frames, where it has one."""
        out = command.copy()
        for w in np.flatnonzero(live >= 0):
            rows = command_rows[traces[live[w]].clip]
            out[w] = rows[min(len(traces[live[w]].ee_pos_err_m) + ahead, len(rows) - 1)]
        return out

    while done_episodes < episodes:
        live = te.episode_ids(env)
        obs = env.observations()
        if command_rows is not None:  # the file's command replaces the reference's
            obs = {**obs, "command_ee": file_commands(live, obs["command_ee"], 0)}
        env.step_inplace(act(obs))
        finished = te.episode_ended(env)
        reason = te.end_reasons(env)
        fell = te.is_fall(reason)
        r = te.readout(env)
        command = env.observations()["command_ee"]
        pos_err, rot_err, hand_target = r.hand_pos_err_m, r.hand_rot_err_rad, r.hand_target_w
        if command_rows is not None:  # judged against the file's next command, as the env's would be
            command = file_commands(live, command, 1)
            hand_target, target_quat = hand_targets_w(command, r.pelvis_pos_w, r.heading_yaw_rad)
            pos_err = np.linalg.norm(r.hand_pos_w - hand_target, axis=-1)
            rot_err = hand_rot_errors_rad(r.hand_quat_w, target_quat)
        hand_command = hand_targets_w(command, r.pelvis_pos_w, r.heading_yaw_rad)[0] if media else None
        pelvis_off_m = r.pelvis_height_m - r.ref_pelvis_height_m
        for w in range(n):
            e = live[w]
            if e < 0:
                continue
            tr = traces[e]
            if finished[w]:
                tr.fell = bool(fell[w])
                tr.end = str(reason[w])
                done_episodes += 1
                continue
            tr.record_frame(r.hand_pos_w[w], pos_err[w], rot_err[w], r.joint_pos_rad[w] - r.ref_joint_pos_rad[w],
                            pelvis_off_m[w], r.pelvis_pos_w[w], r.pelvis_quat_w[w], command[w, ROOT_COMMAND],
                            r.spring_force_w[w], bool(r.kicked[w]))
            if recorded is not None:
                recorded[e].append(r.qpos[w], hand_command[w], hand_target[w], r.push_point_pos_w[w],
                                   r.spring_force_w[w])
        if (te.episode_ids(env) < 0).all() and done_episodes < episodes:
            break  # cannot happen: every live episode ends by its clip's end
    wall = time.perf_counter() - t0
    made = write_media(traces, recorded, media) if media else None
    result = summarize_by_clip(traces)
    result.update({"policy": str(ckpt), "pushes": pushes, "seed": seed, "wall_s": round(wall, 1),
                   "motions": [str(m) for m in motions]})
    if true_groups:
        result["true_groups"] = list(true_groups)
    if isinstance(act, GatedPolicy):
        result["walker"], result["walker_rate"] = str(walker), round(act.walker_rate, 4)
    if made is not None:
        result["media"] = made
    return result


def split_clips(split: str) -> list[Path]:
    """The library files of the manifest's floor clips of ``split`` (all of them must exist)."""
    paths = clip_paths(read_manifest(default_manifest()), split=split)
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"--split {split}: {len(missing)} clips of {default_manifest()} are not in the "
                                f"library (first: {missing[0]}); run `make assets`")
    return paths


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ceer-eval", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("tracking", help="whole-body tracking of clips (teacher)")
    p.add_argument("--policy", type=Path, required=True)
    clips = p.add_mutually_exclusive_group(required=True)
    clips.add_argument("--motions", type=Path, nargs="+")
    clips.add_argument("--split", choices=SPLITS, help="the manifest's floor clips of this split")
    clips.add_argument("--commands", type=Path, nargs="+",
                       help="EE-root command files (CSV, `ceer-motions commands`) for a student")
    p.add_argument("--pushes", choices=PUSH_MODES, default="default",
                   help="default: training's spring forces and pelvis kicks; springs or kicks: one; off: neither")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--playback-rate", type=float, default=1.0, metavar="R",
                   help="play the clips at R times their recorded speed (a curriculum phase's; default 1)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--num-envs", type=int, default=16, help="worlds simulated at once")
    p.add_argument("--out", type=Path, default=Path("eval_out"))
    p.add_argument("--video", type=Path, default=None, metavar="DIR",
                   help="render MP4s of the episodes here (offscreen; markers: commanded hand targets blue, "
                        "impedance targets green, spring forces red)")
    p.add_argument("--video-episodes", type=int, default=None, metavar="N",
                   help="with --video: only the first N episodes (default: every one)")
    p.add_argument("--plots", type=Path, default=None, metavar="DIR", help="write a PNG of every episode here")
    p.add_argument("--true-groups", nargs="+", default=[], metavar="GROUP", choices=TRUE_GROUPS, help=TRUE_GROUPS_HELP)
    p.add_argument("--walker", type=Path, default=None, metavar="RUN",
                   help="a walker run (stage=walker) the student hands the commands' travel to "
                        "(the command gate, ceer_rl.gate)")
    t1 = sub.add_parser("table1", help="the paper's Table I for runs (ablations), with and without pushes")
    t1.add_argument("--runs", type=Path, nargs="+", required=True, help="run folders or checkpoint folders")
    t1_clips = t1.add_mutually_exclusive_group()
    t1_clips.add_argument("--motions", type=Path, nargs="+")
    t1_clips.add_argument("--split", choices=SPLITS, default="held_out")
    t1.add_argument("--episodes", type=int, default=45, help="per run and push mode")
    t1.add_argument("--seed", type=int, default=0)
    t1.add_argument("--num-envs", type=int, default=16)
    t1.add_argument("--out", type=Path, default=Path("eval_out"))
    es = sub.add_parser("estimators", help="a student's estimators against the true groups on clips")
    es.add_argument("--policy", type=Path, required=True)
    es_clips = es.add_mutually_exclusive_group()
    es_clips.add_argument("--motions", type=Path, nargs="+")
    es_clips.add_argument("--split", choices=SPLITS, default="held_out")
    es.add_argument("--pushes", choices=PUSH_MODES, default="off")
    es.add_argument("--episodes", type=int, default=45)
    es.add_argument("--seed", type=int, default=0)
    es.add_argument("--num-envs", type=int, default=16)
    es.add_argument("--out", type=Path, default=Path("eval_out"))
    es.add_argument("--driver", type=Path, default=None, metavar="POLICY",
                    help="this policy plays (a student or a teacher); the estimators are judged on its frames")
    fe = sub.add_parser("fit-estimator", help="what f_p could reach from the student's inputs (and the pelvis "
                                              "accelerometer), fitted offline on its training env's frames")
    fe.add_argument("--policy", type=Path, required=True)
    fe.add_argument("--imu-readings", type=int, nargs="+", default=[0, 3, 25], metavar="H",
                    help="one fit per count of the accelerometer's newest readings (0: none)")
    fe.add_argument("--noise", choices=("on", "off"), default="on", help="the training's observation noise")
    fe.add_argument("--train-steps", type=int, default=1300)
    fe.add_argument("--test-steps", type=int, default=350)
    fe.add_argument("--num-envs", type=int, default=64)
    fe.add_argument("--epochs", type=int, default=30)
    fe.add_argument("--seed", type=int, default=11, help="the training frames' env seed (the test's: +1)")
    fe.add_argument("--out", type=Path, default=Path("eval_out"))
    sc = sub.add_parser("scorecard", help="a student's acceptance numbers: unseen clips, root commands, sim2sim")
    sc.add_argument("--policy", type=Path, required=True)
    sc.add_argument("--episodes-per-clip", type=int, default=4)
    sc.add_argument("--seed", type=int, default=0)
    sc.add_argument("--num-envs", type=int, default=16)
    sc.add_argument("--out", type=Path, default=Path("eval_out/scorecard"))
    sc.add_argument("--walker", type=Path, default=None, metavar="RUN",
                    help="every evaluation runs the command gate of the student and this walker (ceer_rl.gate)")
    sc.add_argument("--benchmarks", type=Path, default=None, metavar="FILE", help="also write the report into FILE")
    sc.add_argument("--media", type=Path, default=None, metavar="DIR", help="an MP4 and a plot of one episode here")
    cp = sub.add_parser("compare", help="policies side by side on the same clips, pushes and seeds (pooled)")
    cp.add_argument("--policies", type=Path, nargs="+", required=True, help="checkpoints or run folders")
    cp_clips = cp.add_mutually_exclusive_group()
    cp_clips.add_argument("--motions", type=Path, nargs="+")
    cp_clips.add_argument("--split", choices=SPLITS, default="held_out")
    cp.add_argument("--pushes", choices=PUSH_MODES, default="default")
    cp.add_argument("--seeds", type=int, nargs="+", default=[0])
    cp.add_argument("--episodes", type=int, default=24, help="per policy and seed")
    cp.add_argument("--num-envs", type=int, default=24, help="worlds simulated at once")
    cp.add_argument("--out", type=Path, default=Path("eval_out/compare"),
                    help="per-seed results (a rerun resumes from them) and compare.json")
    cp.add_argument("--true-groups", nargs="+", default=[], metavar="GROUP", choices=TRUE_GROUPS,
                    help=TRUE_GROUPS_HELP)
    b = sub.add_parser("bins", help="which clips a tracking run starts its episodes in (a checkpoint's adaptive bins)")
    b.add_argument("--policy", type=Path, required=True)
    b.add_argument("--top", type=int, default=10, help="clips listed, by share of episodes")
    b.add_argument("--out", type=Path, default=None, help="also write DIR/bins.json")
    g = sub.add_parser("gait", help="a walker's gait on held commands: speed reached, single support, cadence, "
                                    "foot clearance, falls")
    g.add_argument("--policy", type=Path, required=True, help="a walker run (stage=walker) or checkpoint")
    g.add_argument("--commands", nargs="+", action="extend", default=None, metavar="VX,VY,YAW_RATE",
                   help="commands held, one world each (m/s, m/s, rad/s; default: standing, forward 0.5 and 1, "
                        "backward 0.5, left 0.3, turning +-0.8); one that starts with a minus as "
                        "--commands=-0.5,0,0 (repeatable)")
    g.add_argument("--seconds", type=float, default=6.0, help="each command is held this long")
    g.add_argument("--settle-s", type=float, default=1.0, help="not counted from the start")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--out", type=Path, default=None, help="also write DIR/gait.json")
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
    import torch

    torch.set_num_threads(1)
    if args.cmd == "bins":
        return _bins_main(args)
    if args.cmd == "pull":
        return _pull_main(args)
    if args.cmd == "gait":
        return _gait_main(args)
    if args.cmd == "estimators":
        from ceer_rl.estimators_report import estimator_errors, format_estimators

        return _report(lambda: estimator_errors(args.policy, args.motions or split_clips(args.split), args.pushes,
                                                args.episodes, args.seed, args.num_envs, args.driver),
                       format_estimators, args.out / "estimators.json")
    if args.cmd == "fit-estimator":
        from ceer_rl.estimator_fit import fit_estimator, format_fit

        return _report(lambda: fit_estimator(args.policy, args.imu_readings, args.noise == "on", args.train_steps,
                                             args.test_steps, args.num_envs, args.epochs, args.seed),
                       format_fit, args.out / "fit_estimator.json")
    if args.cmd == "scorecard":
        from ceer_rl.scorecard import format_scorecard, scorecard, write_scorecard_benchmarks

        def card():
            result = scorecard(args.policy, args.out, args.episodes_per_clip, args.seed, args.num_envs,
                               media_dir=args.media, command="ceer-eval " + " ".join(argv or sys.argv[1:]),
                               walker=args.walker)
            if args.benchmarks is not None:
                write_scorecard_benchmarks(result, args.benchmarks)
            return result

        return _report(card, format_scorecard, None)
    if args.cmd == "compare":
        from ceer_rl.compare import compare, format_compare

        return _report(lambda: compare(args.policies, args.motions or split_clips(args.split), args.pushes, args.seeds,
                                       args.episodes, args.num_envs, args.out, true_groups=tuple(args.true_groups)),
                       format_compare, None)
    if args.cmd == "table1":
        from ceer_rl.table1 import format_table1, table1

        return _report(lambda: table1(args.runs, args.motions or split_clips(args.split), args.episodes, args.seed,
                                      args.num_envs), format_table1, args.out / "table1.json")
    def compute():
        motions = None if args.commands else (args.motions or split_clips(args.split))
        media = None
        if args.video or args.plots:
            media = MediaRequest(args.video, args.plots, args.video_episodes)
        return evaluate_tracking(args.policy, motions, args.pushes, args.episodes, args.seed, args.num_envs,
                                 commands=args.commands, media=media, true_groups=tuple(args.true_groups),
                                 playback_rate=args.playback_rate, walker=args.walker)

    return _report(compute,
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
        write_json_atomic(json_path, result)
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


def _gait_main(args) -> int:
    from ceer_rl.gait_report import DEFAULT_COMMANDS, format_gait, gait_report, parse_command

    def compute():
        commands = DEFAULT_COMMANDS if args.commands is None else tuple(parse_command(c) for c in args.commands)
        return gait_report(args.policy, commands, args.seconds, args.settle_s, args.seed)

    return _report(compute, format_gait, None if args.out is None else args.out / "gait.json")


def _bins_main(args) -> int:
    from ceer_rl.bins_report import bins_report, format_report

    def compute():
        return bins_report(args.policy, top=args.top)

    return _report(compute, format_report, None if args.out is None else args.out / "bins.json")


if __name__ == "__main__":
    sys.exit(main())
