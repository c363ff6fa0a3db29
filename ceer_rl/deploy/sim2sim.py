"""``ceer-deploy sim2sim``: the exported student in a control loop written apart from the training
code, as it would run on the robot.

  ceer-deploy sim2sim --onnx FILE (--motions CLIP_OR_DIR... | --commands FILE.csv...)
                      [--pushes off|default|springs|kicks] [--episodes N] [--seed S] [--out DIR]
                      [--sensor-noise default|off] [--physics-hz 1000] [--contact-timeconst-s S]
                      [--video DIR] [--plots DIR]

Everything about the policy comes from the ONNX file's metadata (``ceer_rl.deploy.contract``);
no project config is read. Physics runs at ``--physics-hz`` (1 kHz) on the robot's MJCF with
torque motors; the loop's motor drivers compute the PD torques from the encoders at every
physics step, within the effort limits (``ceer_rl.deploy.robot``). onnxruntime runs the policy at
the contract's rate (50 Hz) on one thread. Its observation comes from sensors only, the pelvis
IMU's orientation and gyro and the joint encoders, with noise (``--sensor-noise``), and the loop
keeps its own observation and action history. ``--contact-timeconst-s`` gives every contact another
softness (the geoms' solref time constant; the model's is 0.02 s; MuJoCo reads one under two
physics steps as two), a contact model the policy was not trained on.

The episodes, disturbances and measures are ``ceer-eval tracking``'s: each clip (or command file)
is played from its start to its end or a fall, in turn; ``--pushes`` gives the evaluation's spring
forces at the hands and torso (``ceer_envs.tasks.track_eval``: the same schedule, from the same
code) and pelvis kicks; a command file plays with ``off`` or ``kicks``. The hands are judged
against their impedance targets (a command file's: its targets), the root against the command's
root part, and a fall is the pelvis's height or tilt leaving the reference's. It prints the same
table and writes the same ``DIR/results.json`` (atomically), with a ``deploy`` entry saying how it ran;
``--video DIR`` and ``--plots DIR`` make ``ceer-eval``'s videos and plots (``ceer_rl.media``).
This module imports neither torch nor the vector env.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np

from ceer_envs import math_np
from ceer_envs.atomic import write_json_atomic
from ceer_envs.command import COLUMNS, hand_targets_w
from ceer_envs.mdp.events import draw_kick
from ceer_envs.mdp.forces import POINT_SITES, ForceCfg, SpringField, point_wrenches
from ceer_envs.mdp.gait import GAIT_CLOCK, gait_clock_features
from ceer_envs.mdp.tracking import pelvis_height_deviates, pelvis_tilt_deviates
from ceer_envs.tasks.track_cfg import FALL_TERMS, TrackTerminationsCfg
from ceer_envs.tasks.track_eval import (
    EVAL_FORCE_MODE_PROBS,
    EVAL_PUSHES,
    HAND_BODIES,
    PUSH_MODES,
    UNSTABLE,
    hand_rot_errors_rad,
)
from ceer_rl.deploy.commands import ClipCommands, CommandStream, FileCommands, Reference
from ceer_rl.deploy.contract import StudentContract
from ceer_rl.deploy.robot import DEFAULT_NOISE, NO_NOISE, PHYSICS_HZ, G1Plant, ProprioObserver, SensorNoise
from ceer_rl.media import EpisodeMedia, MediaRequest, write_media
from ceer_rl.metrics import EpisodeTrace, markdown_table, summarize_by_clip

ROOT_COMMAND = [COLUMNS.index(c) for c in ("root_x", "root_y", "root_yaw")]
COMMAND_PUSHES = ("off", "kicks")
CLIP_END = "clip_end"
STOPPED = "stopped"
"""End reason of an episode its caller stopped (``ceer-play``'s viewer closed, its steps done)."""
_UNSTABLE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                      mujoco.mjtWarning.mjWARN_BADQACC)


class OnnxStudent:
    """The exported student on onnxruntime, one thread: (proprio (1, D), command (16,)[, gait clock
    (2,)]) -> action (29,)."""

    def __init__(self, path: Path) -> None:
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        self.session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])

    def __call__(self, proprio: np.ndarray, command: np.ndarray, clock: np.ndarray | None = None) -> np.ndarray:
        feeds = {"proprio": proprio.astype(np.float32), "command_ee": command.reshape(1, -1).astype(np.float32)}
        if clock is not None:
            feeds[GAIT_CLOCK] = clock.reshape(1, -1).astype(np.float32)
        return self.session.run(["actions"], feeds)[0][0]


@dataclass(frozen=True)
class Disturbances:
    """The evaluation's pushes of one ``--pushes`` mode (``ceer_envs.tasks.track_eval``)."""

    springs: bool
    kick_speed_m_s: float
    kick_interval_s: tuple[float, float]

    @classmethod
    def of(cls, pushes: str) -> Disturbances:
        if pushes not in PUSH_MODES:
            raise ValueError(f"--pushes {pushes}: expected one of {', '.join(PUSH_MODES)}")
        return cls(springs=pushes in ("default", "springs"),
                   kick_speed_m_s=EVAL_PUSHES.speed_m_s if pushes in ("default", "kicks") else 0.0,
                   kick_interval_s=tuple(EVAL_PUSHES.interval_s))


class Sim2Sim:
    """The deployment loop of one exported student on one simulated robot."""

    def __init__(self, onnx: Path, physics_hz: int = PHYSICS_HZ, noise: SensorNoise = DEFAULT_NOISE,
                 contact_timeconst_s: float | None = None) -> None:
        self.contract = StudentContract.read(onnx)
        self.policy = OnnxStudent(onnx)
        self.plant = G1Plant(self.contract, physics_hz, contact_timeconst_s=contact_timeconst_s)
        self.observer = ProprioObserver(self.contract)
        self.noise = noise
        m = self.plant.model
        sites = np.array([m.site(s).id for s in POINT_SITES])
        self.point_sites, self.point_bodies = sites, m.site_bodyid[sites]
        self.hand_bodies = np.array([m.body(b).id for b in HAND_BODIES])
        self.dt = 1.0 / self.contract.policy_hz
        self.kp_imp = np.array(ForceCfg().impedance_kp_n_m)
        self.terminations = TrackTerminationsCfg()

    def clock(self, time_s: float) -> np.ndarray | None:
        """The graph's ``gait_clock`` input at ``time_s`` since the episode began; None without one."""
        period = self.contract.gait_clock_period_s
        return gait_clock_features(np.array(time_s), period) if period else None

    def point_pos_w(self) -> np.ndarray:
        """The push points (left hand, right hand, torso) now, world frame. Shape: (1, 3, 3)"""
        return self.plant.data.site_xpos[self.point_sites][None].copy()

    def _unstable(self, warnings_before: np.ndarray) -> bool:
        d = self.plant.data
        now = np.array([d.warning[w].number for w in _UNSTABLE_WARNINGS])
        return bool((now != warnings_before).any() or not np.isfinite(d.qpos).all() or not np.isfinite(d.qvel).all())

    def episode(self, source: ClipCommands | CommandStream, disturbances: Disturbances,
                rng: np.random.Generator, media: EpisodeMedia | None = None,
                on_step: Callable[[Reference, np.ndarray, np.ndarray], bool] | None = None) -> EpisodeTrace:
        """Play ``source`` from its start to its end or a fall; the trace ``ceer-eval`` keeps (and,
        into ``media``, what a video and a plot of it need). ``on_step(reference, hand targets (2, 3),
        spring forces (3, 3))`` after every policy step (a viewer's): False ends the episode (``stopped``)."""
        plant, d = self.plant, self.plant.data
        trace = EpisodeTrace(clip=source.name, dt=self.dt)
        plant.set_state(*source.start_state())
        springs = SpringField(ForceCfg(enabled=disturbances.springs, mode_probs=EVAL_FORCE_MODE_PROBS), 1)
        springs.start_episodes(np.zeros(1, int), rng, self.point_pos_w())
        kick_timer = rng.uniform(*disturbances.kick_interval_s)
        warnings = np.array([d.warning[w].number for w in _UNSTABLE_WARNINGS])
        ref = self._reference(source, 0.0)
        obs = self.observer.reset(plant.sense(self.noise, rng))
        k = 0
        while True:
            action = self.policy(obs, ref.command, self.clock(k * self.dt))
            self.observer.act(action)
            target = plant.joint_target(action)
            kicked = False
            if disturbances.kick_speed_m_s > 0:
                kick_timer -= self.dt
                if kick_timer <= 0.0:
                    d.qvel[0:3] += draw_kick(rng, 1, disturbances.kick_speed_m_s)[0]
                    plant.refresh()
                    kick_timer = rng.uniform(*disturbances.kick_interval_s)
                    kicked = True
            point = self.point_pos_w()
            force = springs.advance(rng, point, self.dt)
            wrench = point_wrenches(point, d.xipos[self.point_bodies][None], force)[0]
            d.xfrc_applied[:] = 0.0
            for p, b in enumerate(self.point_bodies):
                d.xfrc_applied[b] += wrench[p]
            plant.step(target)
            k += 1
            t = k * self.dt
            ref = self._reference(source, t)
            end = self._end_reason(ref, warnings)
            if end is not None or source.ended(t):
                trace.fell = end is not None
                trace.end = end or CLIP_END
                return trace
            x_imp, _ = springs.impedance(ref.point_ref_w[None], ref.point_ref_vel_w[None], self.kp_imp, self.dt)
            self._record(trace, ref, x_imp[0, :2], force[0], kicked)
            if media is not None:
                hand_command = hand_targets_w(ref.command[None], d.qpos[None, 0:3],
                                              math_np.yaw_from_quat(d.qpos[None, 3:7]))[0][0]
                media.append(d.qpos, hand_command, x_imp[0, :2], self.point_pos_w()[0], force[0])
            if on_step is not None and not on_step(ref, x_imp[0, :2], force[0]):
                trace.end = STOPPED
                return trace
            obs = self.observer.observe(plant.sense(self.noise, rng))

    def _reference(self, source: ClipCommands | CommandStream, t: float) -> Reference:
        q = self.plant.data.qpos
        return source.reference(t, q[0:3].copy(), q[3:7].copy())

    def _end_reason(self, ref: Reference, warnings: np.ndarray) -> str | None:
        """A fall's reason (the evaluation's terms, in their order), or None."""
        if self._unstable(warnings):
            return UNSTABLE
        q, c = self.plant.data.qpos, self.terminations
        height, tilt = FALL_TERMS
        falls = {height: pelvis_height_deviates(q[2:3], np.array([ref.pelvis_height_m]), c.anchor_height_max_m)[0],
                 tilt: pelvis_tilt_deviates(q[None, 3:7], ref.pelvis_quat_w[None], c.anchor_orientation_max_gz)[0]}
        return next((name for name in FALL_TERMS if falls[name]), None)

    def _record(self, trace: EpisodeTrace, ref: Reference, hand_target_w: np.ndarray, force_w: np.ndarray,
                kicked: bool) -> None:
        d = self.plant.data
        hands = d.site_xpos[self.point_sites[:2]]
        hand_quat = d.xquat[self.hand_bodies]
        trace.record_frame(hands, np.linalg.norm(hands - hand_target_w, axis=-1),
                           hand_rot_errors_rad(hand_quat, ref.hand_quat_w),
                           d.qpos[self.plant.joint_qpos_adr] - ref.joint_pos_rad, d.qpos[2] - ref.pelvis_height_m,
                           d.qpos[0:3], d.qpos[3:7], ref.command[ROOT_COMMAND], force_w, kicked)


def sim2sim(onnx: Path, motions: list[Path] | None = None, commands: list[Path] | None = None,
            pushes: str = "default", episodes: int = 20, seed: int = 0, physics_hz: int = PHYSICS_HZ,
            sensor_noise: bool = True, media: MediaRequest | None = None,
            contact_timeconst_s: float | None = None) -> dict:
    """Run the episodes (see the module docstring); ``ceer-eval tracking``'s result, with ``deploy``."""
    if (motions is None) == (commands is None):
        raise ValueError("sim2sim: give either motions or commands")
    if commands is not None and pushes not in COMMAND_PUSHES:
        raise ValueError(f"--commands with --pushes {pushes}: a command file plays with {' or '.join(COMMAND_PUSHES)} "
                         "(the spring forces' anchors are a clip's hands)")
    if episodes < 1:
        raise ValueError(f"--episodes {episodes}: expected at least 1")
    disturbances = Disturbances.of(pushes)
    noise = DEFAULT_NOISE if sensor_noise else NO_NOISE
    loop = Sim2Sim(Path(onnx), physics_hz, noise, contact_timeconst_s)
    c = loop.contract
    if commands is not None:
        sources = [FileCommands(p, c.policy_hz, loop.plant.stand_qpos) for p in commands]
    else:
        files = [f for p in motions for f in (sorted(Path(p).rglob("*.npz")) if Path(p).is_dir() else [Path(p)])]
        if not files:
            raise FileNotFoundError(f"--motions {[str(m) for m in motions]}: no .npz clips")
        sources = [ClipCommands(f, loop.plant.model, c.command_root_horizon_s) for f in files]
    names = [s.name for s in sources]
    twins = sorted({n for n in names if names.count(n) > 1})
    if twins:
        raise ValueError(f"--{'commands' if commands is not None else 'motions'}: more than one file is named "
                         f"{twins} (the results are kept per name)")
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    traces, recorded = [], [EpisodeMedia() for _ in range(episodes)] if media else None
    for i in range(episodes):
        traces.append(loop.episode(sources[i % len(sources)], disturbances, rng, recorded[i] if media else None))
        print(f"episode {i + 1}/{episodes}: {traces[-1].clip}, {len(traces[-1].ee_pos_err_m) * loop.dt:.1f} s, "
              f"{traces[-1].end}", file=sys.stderr, flush=True)
    wall = time.perf_counter() - t0
    made = write_media(traces, recorded, media) if media else None
    result = summarize_by_clip(traces)
    result.update({"policy": str(onnx), "pushes": pushes, "seed": seed, "wall_s": round(wall, 1),
                   "motions": [str(m) for m in motions or []], "commands": [str(p) for p in commands or []],
                   "deploy": {"physics_hz": physics_hz, "policy_hz": c.policy_hz, "sensor_noise": asdict(noise),
                              "contact_timeconst_s": contact_timeconst_s,  # None: the model's
                              "pd": "torque motors, tau = clip(kp (q* - q) - kd qdot, effort limit) at every "
                                    "physics step"}})
    if made is not None:
        result["media"] = made
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ceer-deploy", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("sim2sim", help="the exported student in a deployment loop on the robot's MJCF")
    p.add_argument("--onnx", type=Path, required=True, help="a file written by `ceer-export onnx`")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--motions", type=Path, nargs="+", help="clips (npz) or folders of them")
    src.add_argument("--commands", type=Path, nargs="+", help="EE-root command files (CSV)")
    p.add_argument("--pushes", choices=PUSH_MODES, default="default")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("eval_out/sim2sim"))
    p.add_argument("--sensor-noise", choices=("default", "off"), default="default")
    p.add_argument("--physics-hz", type=int, default=PHYSICS_HZ)
    p.add_argument("--contact-timeconst-s", type=float, default=None, metavar="S",
                   help="every contact's solref time constant (default: the model's, 0.02 s)")
    p.add_argument("--video", type=Path, default=None, metavar="DIR", help="MP4s of the episodes (as ceer-eval's)")
    p.add_argument("--video-episodes", type=int, default=None, metavar="N", help="with --video: the first N only")
    p.add_argument("--plots", type=Path, default=None, metavar="DIR", help="a PNG of every episode")
    args = parser.parse_args(argv)
    try:
        media = MediaRequest(args.video, args.plots, args.video_episodes) if args.video or args.plots else None
        result = sim2sim(args.onnx, args.motions, args.commands, args.pushes, args.episodes, args.seed,
                         args.physics_hz, args.sensor_noise == "default", media, args.contact_timeconst_s)
    except (FileNotFoundError, ValueError, KeyError) as exc:
        print(f"ceer-deploy: error: {exc}", file=sys.stderr)
        return 1
    print(markdown_table(result))
    out = args.out / "results.json"
    write_json_atomic(out, result)
    print(f"\nwrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
