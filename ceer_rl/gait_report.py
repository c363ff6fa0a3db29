"""``ceer-eval gait``: what a walker does with each of a few held commands.

Each command (vx, vy in m/s in the heading frame, turning rate in rad/s) is held by one world of the
walker's own task (``CEER/G1Walk-v0``) for ``seconds``, from the standing pose, without pushes,
randomisation or observation noise, the hands and height at the standing command's (a walker
whose task ramps its command, ``task.command.ramp_m_s2``, gets there at that ramp). After the
first ``settle_s`` it reports the mean velocity and turning rate the pelvis reached, the shares of
time in single support and in flight, the touchdowns per second per foot (a steady gait of period
T has 1/T), the swinging feet's peak clearance, and whether and when it fell. A walker that leans
towards the command with both feet down shows 0 single support and 0 touchdowns; one that steps
shows its cadence.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from ceer_envs.mdp import locomotion as loco
from ceer_envs.mdp import state
from ceer_envs.mdp import velocity_command as vcmd
from ceer_envs.mdp.tracking import FEET_BODIES, _ids
from ceer_rl.config import load_run_config, make_env, runner_cfg
from ceer_rl.eval import resolve_policy
from ceer_rl.rsl_adapter import load_policy

WALK_TASK = "CEER/G1Walk-v0"
DEFAULT_COMMANDS = ((0.0, 0.0, 0.0), (0.5, 0.0, 0.0), (1.0, 0.0, 0.0), (-0.5, 0.0, 0.0), (0.0, 0.3, 0.0),
                    (0.0, 0.0, 0.8), (0.0, 0.0, -0.8))
"""Standing, forward at 0.5 and 1 m/s, backward, to the left, turning both ways."""


def parse_command(text: str) -> tuple[float, float, float]:
    """``"VX,VY,YAW_RATE"`` (m/s, m/s, rad/s) as three numbers; anything else is an error naming it."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not all(np.isfinite(values)):
        raise ValueError(f"--commands {text!r}: expected VX,VY,YAW_RATE (three numbers: m/s, m/s, rad/s)")
    return values


def gait_statistics(contact: np.ndarray, clearance_m: np.ndarray, velocity: np.ndarray, dt: float) -> dict:
    """The gait of one world's steps: ``contact`` (T, 2) the feet on the ground, ``clearance_m``
    (T, 2) their height above standing, ``velocity`` (T, 3) the pelvis's (vx, vy) in the heading
    frame and turning rate; ``dt`` the step (s)."""
    n = len(contact)
    if n == 0:
        return {"seconds": 0.0}
    down = contact.sum(axis=1)
    touchdowns = np.count_nonzero(contact[1:] & ~contact[:-1], axis=0)
    swinging = clearance_m[~contact]
    mean = velocity.mean(axis=0)
    return {"seconds": round(n * dt, 3), "vx_m_s": round(float(mean[0]), 3), "vy_m_s": round(float(mean[1]), 3),
            "yaw_rate_rad_s": round(float(mean[2]), 3),
            "single_support_share": round(float(np.mean(down == 1)), 3),
            "flight_share": round(float(np.mean(down == 0)), 3),
            "touchdowns_per_s_per_foot": round(float(touchdowns.mean() / (n * dt)), 3),
            "peak_clearance_m": round(float(swinging.max()) if swinging.size else 0.0, 3)}


def gait_report(policy: Path, commands: tuple[tuple[float, float, float], ...] = DEFAULT_COMMANDS,
                seconds: float = 6.0, settle_s: float = 1.0, seed: int = 0) -> dict:
    """Hold each of ``commands`` for ``seconds`` (see the module docstring)."""
    if not seconds > settle_s >= 0.0:
        raise ValueError(f"--seconds {seconds} --settle-s {settle_s}: expected seconds > settle_s >= 0")
    if not commands:
        raise ValueError("--commands: expected at least one VX,VY,YAW_RATE")
    ckpt, config_path = resolve_policy(policy)
    cfg = load_run_config(config_path)
    if cfg.stage.task != WALK_TASK:
        raise ValueError(f"--policy {policy}: {config_path} is a {cfg.stage.task} run; expected a walker "
                         f"({WALK_TASK}, `ceer-train stage=walker`)")
    held = {"pushes.speed_m_s": 0.0, "randomization.enabled": False, "observations.noise": False,
            "episode_length_s": seconds + 1.0, "command.resample_s": [seconds + 1.0, seconds + 1.0]}
    cfg = cfg.copy()
    for key, value in held.items():
        OmegaConf.update(cfg, f"task.{key}", value)
    n = len(commands)
    env = make_env(cfg, num_envs=n, seed=seed)
    env.reset(seed=seed)
    comp, feet = env.components[vcmd.VELOCITY_COMMAND], env.components[loco.FEET]
    comp.hold(np.asarray(commands, dtype=float))
    comp.root_z_m[:] = comp.standing_command[2]
    comp.hands[:] = comp.standing_command[vcmd.HAND_COLUMNS]
    act = load_policy(ckpt, env, runner_cfg(cfg))
    feet_ids = _ids(env, FEET_BODIES)
    steps, settle = int(round(seconds / env.step_dt)), int(round(settle_s / env.step_dt))
    contact, clearance, velocity = (np.zeros((steps, n, k)) for k in (2, 2, 3))
    fell_at = np.full(n, np.nan)
    for k in range(steps):
        # the held command (the first observation still shows the one drawn at the reset)
        env.step_inplace(act({**env.observations(), "command_ee": comp.command_ee().astype(np.float32)}))
        newly = env.terminated & np.isnan(fell_at)
        fell_at[newly] = round((k + 1) * env.step_dt, 3)
        contact[k] = feet.contact
        clearance[k] = state.body_pos_w(env)[:, feet_ids, 2] - feet.stand_height_m
        velocity[k, :, 0:2] = state.to_heading(env, state.root_lin_vel_w(env))[:, 0:2]
        velocity[k, :, 2] = state.body_ang_vel_w(env)[:, 0, 2]
    rows = []
    for w, command in enumerate(commands):
        end = steps if np.isnan(fell_at[w]) else int(round(fell_at[w] / env.step_dt)) - 1
        window = slice(settle, max(settle, end))
        rows.append({"command": list(command), "fell_at_s": None if np.isnan(fell_at[w]) else float(fell_at[w]),
                     **gait_statistics(contact[window, w].astype(bool), clearance[window, w], velocity[window, w],
                                       env.step_dt)})
    return {"policy": str(ckpt), "seconds": seconds, "settle_s": settle_s, "seed": seed, "commands": rows}


def format_gait(result: dict) -> str:
    lines = [f"{result['policy']}: each command held {result['seconds']} s (the first {result['settle_s']} s "
             "not counted), no pushes",
             "| command (vx, vy, yaw rate) | vx | vy | yaw rate | single support | flight | touchdowns/s/foot "
             "| peak clearance (m) | fell at (s) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in result["commands"]:
        cells = [f"{r.get(k, float('nan')):.3f}" for k in ("vx_m_s", "vy_m_s", "yaw_rate_rad_s",
                                                           "single_support_share", "flight_share",
                                                           "touchdowns_per_s_per_foot", "peak_clearance_m")]
        fell = "-" if r["fell_at_s"] is None else f"{r['fell_at_s']:.2f}"
        lines.append(f"| {', '.join(f'{c:g}' for c in r['command'])} | {' | '.join(cells)} | {fell} |")
    return "\n".join(lines)
