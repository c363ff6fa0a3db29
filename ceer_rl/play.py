"""``ceer-play``: a policy running live in the MuJoCo viewer.

  ceer-play --policy PATH (--motions CLIP | --commands FILE.csv | --keyboard)
            [--pushes off|default|springs|kicks] [--seed S] [--record FILE.csv]
            [--headless --steps N] [--keys "STEP:KEY,..."] [--walker WALKER]

``--motions``: a teacher or a student tracks the clip (its reference's commands), again from the
start whenever it ends or the robot falls. ``--commands``: a command file drives a student, from a
standing start. ``--keyboard``: the keys drive a student (``ceer_rl.teleop``: W/A/S/D/Q/E walk and
turn, I/K, J/L, U/O move both hands, x and z shared, y mirrored; R/F the pelvis; SPACE stops; H
homes); press them in the viewer window. ``--walker RUN``: the student hands the command's travel
to a walker (``stage=walker``) through the command gate (``ceer_rl.gate``). The viewer draws the
commanded hand targets (blue), the impedance targets (green) and the spring forces (red arrows).
The simulation is the evaluation's (``ceer-eval tracking``), paced to real time.

``--policy FILE.onnx``: an exported student in the deployment loop instead
(``ceer-deploy sim2sim``: 1 kHz physics with torque motors, observations from sensors), on a clip,
a command file or the keyboard.

``--headless``: no window (where no display exists), for ``--steps`` policy steps, as fast as it
goes; ``--keys``: a scripted key sequence, pressed before the given policy steps (also with a
window). ``--record FILE.csv``: the commands sent, as a command file (``ceer-eval tracking
--commands`` replays it).
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from ceer_envs import math_np
from ceer_envs.command import commands_from_clip, hand_targets_w, write_command_csv
from ceer_envs.motion import load_motion, save_motion
from ceer_envs.render import ARROW_M_PER_N, draw_markers
from ceer_envs.tasks import track_eval as te
from ceer_rl.eval import (
    COMMAND_PUSHES,
    command_clips,
    gate_runs,
    load_controller,
    load_tracking_run,
    make_eval_env,
    require_student,
    standing_clip,
    standing_height_m,
)
from ceer_rl.teleop import GLFW_KEYS, KeyboardTeleop, parse_key_script

KEYBOARD_CLIP_S = 3600.0
"""The standing reference of a keyboard session (its fall height): one hour, then it starts again."""
KEYBOARD_CLIP_FPS = 1.0
"""Its frame rate: it stands still, so one frame a second says all."""


class KeyQueue:
    """Keys pressed in the viewer (its thread) or scripted, taken by the control loop."""

    def __init__(self, script: dict[int, list[str]] | None = None) -> None:
        self.script = script or {}
        self._pressed: collections.deque[str] = collections.deque()
        self._lock = threading.Lock()

    def viewer_callback(self, keycode: int) -> None:
        if keycode in GLFW_KEYS:
            with self._lock:
                self._pressed.append(GLFW_KEYS[keycode])

    def take(self, step: int) -> list[str]:
        """The keys scripted for policy step ``step`` (once) and those pressed since the last call."""
        with self._lock:
            live = list(self._pressed)
            self._pressed.clear()
        return self.script.pop(step, []) + live


def play(policy: Path, motions: Path | None = None, commands: Path | None = None, keyboard: bool = False,
         pushes: str = "off", seed: int = 0, headless: bool = False, steps: int | None = None,
         keys: str = "", record: Path | None = None, walker: Path | None = None) -> dict:
    """Run the policy (see the module docstring); returns what happened: steps, episode starts, falls.
    ``walker``: a walker run the student hands the commands' travel to (``ceer_rl.gate``)."""
    if sum(x is not None and x is not False for x in (motions, commands, keyboard)) != 1:
        raise ValueError("ceer-play: give one of --motions, --commands, --keyboard")
    if not headless and sys.platform.startswith("linux") and not os.environ.get("DISPLAY") \
            and not os.environ.get("WAYLAND_DISPLAY"):
        raise ValueError("ceer-play: no display (DISPLAY is unset) for the viewer; pass --headless --steps N")
    if headless and steps is None and keyboard:
        raise ValueError("ceer-play --keyboard --headless: give --steps N (a keyboard session has no end)")
    script = parse_key_script(keys)
    if script and not keyboard:
        raise ValueError("ceer-play: --keys needs --keyboard")
    if Path(policy).suffix == ".onnx":
        if walker is not None:
            raise ValueError("ceer-play --walker: gates checkpoints (give the student's run), or play the gate's own "
                             "graph: `ceer-export onnx --policy STUDENT --walker WALKER`, then --policy gated.onnx")
        return _play_onnx(Path(policy), motions, commands, keyboard, pushes, seed, headless, steps,
                          KeyQueue(script), record)
    ckpt, cfg = load_tracking_run(policy)
    cfg, walker_run = gate_runs(ckpt, cfg, walker)
    if commands is not None or keyboard:
        require_student(ckpt, cfg, "--commands" if commands is not None else "--keyboard")
        if pushes not in COMMAND_PUSHES:
            raise ValueError(f"ceer-play with commands: --pushes {pushes}; expected {' or '.join(COMMAND_PUSHES)}")
    with tempfile.TemporaryDirectory(prefix="ceer-play-") as tmp:
        rows, teleop = None, None
        if motions is not None:
            if not Path(motions).is_file():
                raise FileNotFoundError(f"--motions {motions}: not a clip file (npz)")
            clip_path = Path(motions)
        elif commands is not None:
            rows = next(iter(command_clips([Path(commands)], Path(tmp)).values()))
            clip_path = next(Path(tmp).glob("*.npz"))
        else:
            z = standing_height_m()
            clip = standing_clip(np.full(int(KEYBOARD_CLIP_S * KEYBOARD_CLIP_FPS) + 1, z), "keyboard",
                                 KEYBOARD_CLIP_FPS)
            clip_path = save_motion(clip, Path(tmp) / "keyboard.npz")
            teleop = KeyboardTeleop(commands_from_clip(clip)[0])
        env = make_eval_env(cfg, [clip_path], pushes, 1, seed)
        te.play_clips(env, [0] * 100_000)
        env.reset(seed=seed)
        act = load_controller(ckpt, cfg, env, walker_run=walker_run)
        if steps is None and headless:  # the clip once (a command file: its rows)
            steps = len(rows) - 1 if rows is not None else int(round(load_motion(clip_path).duration_s / env.step_dt))
        return _run(env, act, rows, teleop, KeyQueue(script), headless, steps, record)


def _run(env, act, rows, teleop, keys: KeyQueue, headless: bool, steps: int | None, record: Path | None) -> dict:
    viewer, data, model = None, None, None
    if not headless:
        viewer, model, data, threads_before = _open_viewer(keys)
    sent, episodes, falls, frame, k = [], 1, 0, 0, 0
    t_start = time.perf_counter()
    try:
        while (steps is None or k < steps) and (viewer is None or viewer.is_running()):
            for key in keys.take(k):
                if teleop is not None:
                    teleop.press(key)
            obs = env.observations()
            if teleop is not None or rows is not None:
                command = teleop.command() if teleop is not None else rows[min(frame, len(rows) - 1)]
                obs = {**obs, "command_ee": command[None].astype(np.float32)}
            sent.append(np.asarray(obs["command_ee"][0], dtype=float))
            env.step_inplace(act(obs))
            k += 1
            frame += 1
            if te.episode_ended(env)[0]:
                episodes += 1
                falls += int(te.is_fall(te.end_reasons(env))[0])
                frame = 0
            if viewer is not None:
                _show(viewer, model, data, env, sent[-1])
                time.sleep(max(0.0, t_start + k * env.step_dt - time.perf_counter()))
    finally:
        if viewer is not None:
            _close_viewer(viewer, threads_before)
    if record is not None:
        write_command_csv(record, np.arange(len(sent)) * env.step_dt, np.asarray(sent).reshape(-1, 16))
    return {"steps": k, "episodes": episodes, "falls": falls, "wall_s": round(time.perf_counter() - t_start, 2),
            "recorded": None if record is None else str(record)}


def _show(viewer, model, data, env, command: np.ndarray) -> None:
    """Mirror the env's world into the viewer's data, with the markers."""
    r = te.readout(env)
    _mirror(viewer, model, data, r.qpos[0], command, r.hand_target_w[0], r.push_point_pos_w[0], r.spring_force_w[0])


def _mirror(viewer, model, data, qpos: np.ndarray, command: np.ndarray, hand_target_w: np.ndarray,
            point_pos_w: np.ndarray, force_w: np.ndarray) -> None:
    """Show the robot at ``qpos`` in the viewer with the commanded hand targets, the impedance
    targets (2, 3) and the spring forces (3, 3) at the push points (3, 3)."""
    import mujoco

    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    hand_cmd = hand_targets_w(command[None], qpos[None, 0:3], math_np.yaw_from_quat(qpos[None, 3:7]))[0]
    with viewer.lock():
        viewer.user_scn.ngeom = 0
        draw_markers(viewer.user_scn, [("command", hand_cmd[0]), ("impedance", hand_target_w)],
                     [("force", np.concatenate((point_pos_w, force_w * ARROW_M_PER_N), -1))])
    viewer.sync()


def _open_viewer(keys: KeyQueue):
    """The passive viewer on the G1 with its meshes: (viewer, model, data, threads before it)."""
    import mujoco
    import mujoco.viewer

    from ceer_robots.g1 import G1Options, compile_g1

    model = compile_g1(G1Options(visual=True))
    data = mujoco.MjData(model)
    threads_before = threading.active_count()
    return mujoco.viewer.launch_passive(model, data, key_callback=keys.viewer_callback), model, data, threads_before


def _close_viewer(viewer, threads_before: int) -> None:
    viewer.close()
    # the viewer's thread tears down its GL context after close(): exiting before it has done so
    # crashes the interpreter
    deadline = time.perf_counter() + 5.0
    while threading.active_count() > threads_before and time.perf_counter() < deadline:
        time.sleep(0.01)


def _play_onnx(onnx: Path, motions: Path | None, commands: Path | None, keyboard: bool, pushes: str, seed: int,
               headless: bool, steps: int | None, keys: KeyQueue, record: Path | None) -> dict:
    """An exported student in the deployment loop (``ceer_rl.deploy``), episode after episode."""
    from ceer_rl.deploy.commands import ClipCommands, FileCommands, TeleopCommands
    from ceer_rl.deploy.sim2sim import COMMAND_PUSHES as DEPLOY_COMMAND_PUSHES
    from ceer_rl.deploy.sim2sim import Disturbances, Sim2Sim

    loop = Sim2Sim(onnx)
    c, teleop = loop.contract, None
    if motions is not None:
        source = ClipCommands(Path(motions), loop.plant.model, c.command_root_horizon_s)
    elif commands is not None:
        source = FileCommands(Path(commands), c.policy_hz, loop.plant.stand_qpos)
    else:
        clip = standing_clip(np.full(2, loop.plant.stand_qpos[2]), "keyboard", 1.0)
        teleop = KeyboardTeleop(commands_from_clip(clip)[0])
        # the keys of step k are pressed as step k's command is read
        source = TeleopCommands(teleop, c.policy_hz, loop.plant.stand_qpos,
                                poll=lambda: [teleop.press(key) for key in keys.take(state["k"])])
    if not isinstance(source, ClipCommands) and pushes not in DEPLOY_COMMAND_PUSHES:
        raise ValueError(f"ceer-play with commands: --pushes {pushes}; expected {' or '.join(DEPLOY_COMMAND_PUSHES)}")
    if steps is None and headless:
        steps = int(round(source.duration_s * c.policy_hz))
    viewer = model = data = None
    if not headless:
        viewer, model, data, threads_before = _open_viewer(keys)
    sent, state = [], {"k": 0, "falls": 0, "episodes": 0}
    t_start = time.perf_counter()

    def on_step(ref, hand_target_w, force_w) -> bool:
        sent.append(np.asarray(ref.command, dtype=float))
        state["k"] += 1
        if viewer is not None:
            _mirror(viewer, model, data, loop.plant.data.qpos.copy(), ref.command, hand_target_w,
                    loop.point_pos_w()[0], force_w)
            time.sleep(max(0.0, t_start + state["k"] / c.policy_hz - time.perf_counter()))
            if not viewer.is_running():
                return False
        return steps is None or state["k"] < steps

    rng = np.random.default_rng(seed)
    try:
        while (steps is None or state["k"] < steps) and (viewer is None or viewer.is_running()):
            trace = loop.episode(source, Disturbances.of(pushes), rng, on_step=on_step)
            state["episodes"] += 1
            state["falls"] += int(trace.fell)
    finally:
        if viewer is not None:
            _close_viewer(viewer, threads_before)
    if record is not None and sent:
        write_command_csv(record, np.arange(len(sent)) / c.policy_hz, np.asarray(sent))
    return {"steps": state["k"], "episodes": state["episodes"], "falls": state["falls"],
            "wall_s": round(time.perf_counter() - t_start, 2), "recorded": None if record is None else str(record)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ceer-play", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", type=Path, required=True,
                        help="a run or checkpoint folder, a model_*.pt, or an exported student (.onnx)")
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--motions", type=Path, help="one clip (npz)")
    src.add_argument("--commands", type=Path, help="one command file (CSV), for a student")
    src.add_argument("--keyboard", action="store_true", help="keyboard teleoperation of a student")
    parser.add_argument("--pushes", choices=te.PUSH_MODES, default="off")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--headless", action="store_true", help="no viewer window (runs --steps steps)")
    parser.add_argument("--steps", type=int, default=None, help="policy steps to run (default: the clip's or file's)")
    parser.add_argument("--keys", default="", help='scripted keys for --keyboard: "0:W,10:I,25:SPACE"')
    parser.add_argument("--walker", type=Path, default=None, metavar="RUN",
                        help="a walker run (stage=walker) the student hands the command's travel to (ceer_rl.gate)")
    parser.add_argument("--record", type=Path, default=None, help="write the commands sent to this CSV")
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    try:
        out = play(args.policy, args.motions, args.commands, args.keyboard, args.pushes, args.seed, args.headless,
                   args.steps, args.keys, args.record, args.walker)
    except (FileNotFoundError, ValueError, KeyError) as exc:
        print(f"ceer-play: error: {exc}", file=sys.stderr)
        return 1
    print(f"ceer-play: {out['steps']} steps, {out['episodes']} episode(s), {out['falls']} fall(s) in {out['wall_s']} s"
          + (f"; wrote {out['recorded']}" if out["recorded"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
