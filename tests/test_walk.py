"""The walking task ``CEER/G1Walk-v0``: velocity commands as EE-root commands, the stepping terms."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ceer_envs import math_np
from ceer_envs.command import commands_from_clip, root_motion_from_velocity, velocity_from_root_motion
from ceer_envs.mdp import locomotion as loco
from ceer_envs.mdp import state
from ceer_envs.mdp import velocity_command as vcmd
from ceer_envs.mdp.tracking import FEET_BODIES, _ids
from ceer_envs.motion import G1Kinematics
from ceer_envs.registry import make_vec_env
from ceer_envs.tasks.walk import WalkTaskCfg

WALK = "CEER/G1Walk-v0"


def test_root_motion_of_a_velocity_is_its_arc():
    v = np.array([[0.5, 0.0], [1.0, 0.0], [0.0, 0.4], [0.3, -0.2]])
    w = np.array([0.0, math.pi / 2, math.pi / 2, 1e-9])
    m = root_motion_from_velocity(v, w)
    # straight: v T; a quarter turn at 1 m/s: the quarter circle of radius 2/pi, ending at (2/pi, 2/pi)
    np.testing.assert_allclose(m[0], [0.5, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(m[1], [2 / math.pi, 2 / math.pi, math.pi / 2], atol=1e-12)
    # sideways at 0.4 m/s while turning a quarter: y = 0.4 sin(pi/2)/(pi/2), x = -0.4 (1 - cos(pi/2))/(pi/2)
    np.testing.assert_allclose(m[2], [-0.8 / math.pi, 0.8 / math.pi, math.pi / 2], atol=1e-12)
    np.testing.assert_allclose(m[3], [0.3, -0.2, 1e-9], atol=1e-9)


def test_velocity_from_root_motion_inverts_it():
    rng = np.random.default_rng(0)
    v, w = rng.uniform(-1, 1, (50, 2)), rng.uniform(-2.5, 2.5, 50)
    v_back, w_back = velocity_from_root_motion(root_motion_from_velocity(v, w))
    np.testing.assert_allclose(v_back, v, atol=1e-12)
    np.testing.assert_allclose(w_back, w, atol=1e-12)


def test_a_clip_on_an_arc_commands_its_velocity():
    """A pelvis that travels at a constant heading-frame velocity and turning rate: the clip's
    commands (``commands_from_clip``) and the walker's (the velocity's arc) are the same numbers."""
    fps, frames, vel, rate = 50.0, 120, np.array([0.6, 0.15]), 0.7
    t = np.arange(frames) / fps
    yaw = 0.3 + rate * t
    a = np.where(t > 0, np.sin(rate * t) / rate, 0.0)
    b = np.where(t > 0, (1 - np.cos(rate * t)) / rate, 0.0)
    dx, dy = a * vel[0] - b * vel[1], b * vel[0] + a * vel[1]  # in the first frame's heading
    c, s = math.cos(0.3), math.sin(0.3)
    root = np.stack([1.0 + c * dx - s * dy, -2.0 + s * dx + c * dy, np.full(frames, 0.75)], axis=1)
    kin = G1Kinematics.shared()
    joints = np.zeros((frames, 29))
    clip = kin.clip_from_root_and_joints(fps, root, math_np.quat_from_yaw(yaw), joints, name="arc")
    cmd = commands_from_clip(clip, kin)
    expect = root_motion_from_velocity(vel[None], np.array([rate]))[0]
    np.testing.assert_allclose(cmd[: frames - 50][:, [0, 1, 3]], np.tile(expect, (frames - 50, 1)), atol=1e-9)


def test_drawn_commands_keep_to_their_ranges_and_the_standing_share():
    cfg = vcmd.VelocityCommandCfg(lin_vel_x_m_s=(0.2, 0.8), lin_vel_y_m_s=(-0.1, 0.1), yaw_rate_rad_s=(-0.5, 0.5),
                                  standing_share=0.25)
    v = vcmd.draw_velocities(np.random.default_rng(0), 20000, cfg)
    still = ~np.any(v != 0, axis=1)
    assert still.mean() == pytest.approx(0.25, abs=0.015)
    moving = v[~still]
    assert moving[:, 0].min() >= 0.2 and moving[:, 0].max() <= 0.8
    assert np.abs(moving[:, 1]).max() <= 0.1 and np.abs(moving[:, 2]).max() <= 0.5
    # below min_speed on both, a draw stands still
    slow = vcmd.draw_velocities(np.random.default_rng(1), 1000, vcmd.VelocityCommandCfg(
        lin_vel_x_m_s=(-0.05, 0.05), lin_vel_y_m_s=(0.0, 0.0), yaw_rate_rad_s=(-0.05, 0.05), standing_share=0.0))
    assert not slow.any()


@pytest.mark.parametrize("field, value, words", [
    ("lin_vel_x_m_s", (1.0, -1.0), "task.command.lin_vel_x_m_s"),
    ("standing_share", 1.5, "task.command.standing_share"),
    ("resample_s", (0.0, 1.0), "task.command.resample_s"),
    ("hand_offset_m", -0.1, "task.command.hand_offset_m"),
    ("root_z_m", (0.8, 0.7), "task.command.root_z_m"),
])
def test_bad_command_settings_are_named(field, value, words):
    with pytest.raises(ValueError, match=words.replace(".", r"\.")):
        vcmd.VelocityCommandCfg(**{field: value})


def test_feet_contact_timers():
    env = make_vec_env(WALK, num_envs=1, seed=0, nthread=1)
    feet = loco.FeetContact(env)
    dt = 0.02
    for contact in ([True, True], [True, False], [True, False], [False, True], [True, True]):
        feet.update(np.array([contact]), dt)
    # the left foot: down, down, down, up (0.02 s), down again (0.02 s); the right: down, up 0.04 s, down 0.04 s
    np.testing.assert_allclose(feet.air_s, [[0.0, 0.0]])
    np.testing.assert_allclose(feet.contact_s, [[0.02, 0.04]])
    assert np.all(feet.stand_height_m > 0) and abs(feet.stand_height_m[0] - feet.stand_height_m[1]) < 1e-9


def test_command_ee_is_the_velocity_arc_with_drawn_height_and_hands():
    env = make_vec_env(WALK, num_envs=400, seed=0, nthread=1)
    comp = env.components[vcmd.VELOCITY_COMMAND]
    cmd = vcmd.command_ee(env)
    np.testing.assert_allclose(cmd[:, 2], comp.root_z_m)
    np.testing.assert_allclose(cmd[:, 4:], comp.hands)
    assert comp.root_z_m.min() >= 0.72 and comp.root_z_m.max() <= 0.79
    # the hands: the standing command's (a standing clip's commands) moved by at most 0.3 m and 0.6 rad per axis
    from ceer_rl.eval import standing_clip

    standing = commands_from_clip(standing_clip(np.full(3, env.stand_qpos[2]), "stand"))[0]
    np.testing.assert_allclose(comp.standing_command, standing, atol=1e-6)
    off = cmd[:, 4:] - standing[4:]
    bound = np.tile([0.3, 0.3, 0.3, 0.6, 0.6, 0.6], 2)
    assert np.all(np.abs(off) <= bound + 1e-6) and np.all(off.std(axis=0) > 0.5 * bound / np.sqrt(3))
    comp.velocity[:3] = [[0.5, 0.0, 0.0], [1.0, 0.0, math.pi / 2], [0.0, 0.0, 0.0]]
    np.testing.assert_allclose(vcmd.command_ee(env)[:3][:, [0, 1, 3]],
                               [[0.5, 0, 0], [2 / math.pi, 2 / math.pi, math.pi / 2], [0, 0, 0]], atol=1e-12)
    # the height is paid against the command's
    comp.root_z_m[:2] = env.sim.qpos[:2, 2] + np.array([0.0, 0.1])
    np.testing.assert_allclose(loco.commanded_height_l2(env)[:2], [0.0, 0.01], atol=1e-12)


def test_commands_are_redrawn_on_their_timer():
    env = make_vec_env(WALK, num_envs=8, seed=0, nthread=1, task={"command": {"resample_s": [0.1, 0.1],
                                                                             "standing_share": 0.0}})
    comp = env.components[vcmd.VELOCITY_COMMAND]
    before = comp.velocity.copy()
    for _ in range(4):  # 0.08 s: not yet
        env.step_inplace(np.zeros((8, 29), np.float32))
    alive = env.episode_length > 0
    np.testing.assert_array_equal(comp.velocity[alive], before[alive])
    for _ in range(2):  # 0.12 s: redrawn
        env.step_inplace(np.zeros((8, 29), np.float32))
    assert np.all(comp.velocity != before)


def test_a_ramped_command_starts_still_and_moves_to_its_draw_at_the_ramp():
    # 2 m/s^2 and 4 rad/s^2 at 0.02 s a step: 0.04 m/s and 0.08 rad/s a step towards the draw
    env = make_vec_env(WALK, num_envs=4, seed=0, nthread=1,
                       task={"command": {"ramp_m_s2": 2.0, "ramp_rad_s2": 4.0, "standing_share": 0.0,
                                         "resample_s": [100.0, 100.0]}, "pushes": {"speed_m_s": 0.0}})
    comp = env.components[vcmd.VELOCITY_COMMAND]
    np.testing.assert_array_equal(comp.velocity, 0.0)  # an episode starts from a still command
    target = np.array([[0.5, 0.0, -1.0], [-1.0, 0.3, 0.1], [0.02, -0.01, 0.0], [1.2, 0.2, 0.9]])
    comp.target[:] = target
    for k in range(1, 4):
        env.step_inplace(np.zeros((4, 29), np.float32))
        step = np.array([0.04, 0.04, 0.08]) * k
        np.testing.assert_allclose(comp.velocity, np.clip(target, -step, step), atol=1e-12)
    before = comp.velocity.copy()
    comp.hold(np.zeros((4, 3)))  # held at 0: it ramps down, one step at a time
    np.testing.assert_array_equal(comp.velocity, before)
    env.step_inplace(np.zeros((4, 29), np.float32))
    np.testing.assert_allclose(comp.velocity, before - np.clip(before, -0.04 * np.array([1, 1, 2]),
                                                               0.04 * np.array([1, 1, 2])), atol=1e-12)
    instant = make_vec_env(WALK, num_envs=1, seed=0, nthread=1).components[vcmd.VELOCITY_COMMAND]
    instant.hold(np.array([[0.3, 0.1, -0.2]]))  # without a ramp: at once
    np.testing.assert_array_equal(instant.velocity, [[0.3, 0.1, -0.2]])
    with pytest.raises(ValueError, match="task.command.ramp_m_s2: -1.0; expected >= 0"):
        make_vec_env(WALK, num_envs=1, seed=0, nthread=1, task={"command": {"ramp_m_s2": -1.0}})


def test_velocity_tracking_and_stepping_rewards():
    env = make_vec_env(WALK, num_envs=2, seed=0, nthread=1, task={"pushes": {"speed_m_s": 0.0}})
    comp, feet = env.components[vcmd.VELOCITY_COMMAND], env.components[loco.FEET]
    yaw = math_np.yaw_from_quat(env.sim.qpos[:, 3:7])
    comp.velocity[:] = [[0.4, 0.1, 0.3], [0.0, 0.0, 0.0]]
    # world 0 moves exactly as commanded (its heading frame's velocity turned to the world), world 1 is off by
    # 0.5 m/s forward and 0.5 rad/s of turning
    v_w = np.stack([np.cos(yaw) * np.array([0.4, 0.5]) - np.sin(yaw) * np.array([0.1, 0.0]),
                    np.sin(yaw) * np.array([0.4, 0.5]) + np.cos(yaw) * np.array([0.1, 0.0])], axis=1)
    env.sim.qvel[:, 0:2] = v_w
    env.sim.qvel[:, 3:6] = 0.0
    env.sim.qvel[:, 5] = [0.3, 0.5]  # the pelvis upright: body z is world z
    env.sim.refresh(np.arange(2))
    np.testing.assert_allclose(loco.lin_vel_track_exp(env, sigma_m_s=0.5), [1.0, math.exp(-1.0)], atol=1e-9)
    np.testing.assert_allclose(loco.yaw_rate_track_exp(env, sigma_rad_s=0.5), [1.0, math.exp(-1.0)], atol=1e-6)
    # single support for 0.3 s on the left while the right swings 0.3 s: paid 0.3 (capped at 0.4), if moving
    feet.contact[:] = [[True, False], [True, False]]
    feet.contact_s[:] = [[0.5, 0.0], [0.5, 0.0]]
    feet.air_s[:] = [[0.0, 0.3], [0.0, 0.3]]
    np.testing.assert_allclose(loco.feet_air_time_biped(env, threshold_s=0.4), [0.3, 0.0])
    np.testing.assert_allclose(loco.still_feet_air(env), [0.0, 1.0])
    feet.contact[:] = True
    np.testing.assert_allclose(loco.feet_air_time_biped(env), [0.0, 0.0])  # double support pays nothing
    assert np.all(loco.feet_flight(env) == 0.0)


def test_walk_settings_compose_and_reach_the_env():
    cfg = WalkTaskCfg()
    assert cfg.observations.imu_history == 25  # the student's proprio
    env = make_vec_env(WALK, num_envs=2, seed=0, nthread=1, task={"rewards": {"feet_air_time": 0.0}})
    assert "feet_air_time" not in env.rewards.terms
    student = make_vec_env("CEER/G1EERoot-v0", num_envs=1, seed=0, nthread=1,
                           task={"observations": {"imu_history": 25}})
    assert env.observation_layout()["proprio"] == student.observation_layout()["proprio"]
    assert env.observation_layout()["command_ee"][0]["width"] == 16


SHIPPED_STUDENT = Path(__file__).resolve().parents[1] / "checkpoints" / "student"


@pytest.fixture(scope="module")
def walker_run(tmp_path_factory):
    """A walker of one PPO iteration without the gait clock or the expert (``ceer-train stage=walker``
    so changed, tiny networks): its run folder."""
    import subprocess
    import sys

    run = tmp_path_factory.mktemp("walker") / "run"
    train = [sys.executable, "-m", "ceer_rl.train", "stage=walker", f"run_dir={run}", "max_iterations=1",
             "env.num_envs=4", "env.sim_threads=1", "algo.num_steps_per_env=4", "algo.actor.hidden_dims=[16]",
             "algo.critic.hidden_dims=[16]", "init_from=null", "schedule=[]", "task.loco_expert=false",
             "task.observations.gait_clock_period_s=0", "algo.obs_groups.actor=[proprio,command_ee]",
             "algo.obs_groups.critic=[proprio,command_ee,privileged]"]
    proc = subprocess.run(train, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return run


def _command_file(path: Path, vx_m_s: float) -> Path:
    """60 rows (1.2 s) of the standing command travelling forward at ``vx_m_s``."""
    from ceer_envs.command import write_command_csv

    env = make_vec_env(WALK, num_envs=1, seed=0, nthread=1)
    rows = np.tile(env.components[vcmd.VELOCITY_COMMAND].standing_command, (60, 1))
    rows[:, 0] = vx_m_s  # the root's travel over the 1-s horizon
    return write_command_csv(path, np.arange(60) / 50.0, rows)


def test_a_walker_plays_a_command_file_in_the_students_task(walker_run, tmp_path):
    """``stage=walker`` trains; ``ceer-eval tracking --commands`` plays a file to its policy in
    ``CEER/G1EERoot-v0`` and measures the root against the file's root part; ``ceer-play
    --keyboard`` drives it."""
    from ceer_rl.eval import evaluate_tracking, load_tracking_run

    run = walker_run
    ckpt, cfg = load_tracking_run(run)
    assert ckpt.name == "model_0.pt" and cfg.stage.task == "CEER/G1EERoot-v0"
    assert cfg.task.observations.imu_history == 25
    csv = _command_file(tmp_path / "forward.csv", 0.3)
    result = evaluate_tracking(run, commands=[csv], pushes="off", episodes=1, num_envs=1)
    assert result["episodes"] == 1 and result["commands"] == [str(csv)]
    # one iteration does not walk (it falls within a second or two): the episode ran on the walker's policy
    assert result["frames"] > 0 and result["policy"] == str(ckpt) and "root_disp_err_m" in result
    # the keyboard drives it too (ceer-play, headless): W is 0.1 m/s forward
    from ceer_envs.command import COLUMNS, read_command_csv
    from ceer_rl.play import main as play_main

    record = tmp_path / "keys.csv"
    assert play_main(["--policy", str(run), "--keyboard", "--headless", "--steps", "20", "--keys", "0:W",
                      "--record", str(record)]) == 0
    _, keys = read_command_csv(record)
    np.testing.assert_allclose(keys[:, COLUMNS.index("root_x")], 0.1, atol=1e-9)


def test_the_command_gate_hands_travel_to_the_walker(walker_run, tmp_path):
    """``--walker``: the shipped student stands, the walker travels (``ceer_rl.gate``), in
    ``ceer-eval tracking``, ``ceer-play`` and one exported graph that acts as the runtime gate does."""
    import torch

    from ceer_envs.motion import save_motion
    from ceer_rl.deploy.contract import read_metadata
    from ceer_rl.eval import (
        evaluate_tracking,
        gate_runs,
        load_controller,
        load_tracking_run,
        make_eval_env,
        standing_clip,
    )
    from ceer_rl.export import export_onnx, gated_policy
    from ceer_rl.play import main as play_main

    run, student = walker_run, SHIPPED_STUDENT
    forward, still = _command_file(tmp_path / "forward.csv", 0.3), _command_file(tmp_path / "still.csv", 0.0)
    gated = evaluate_tracking(student, commands=[forward, still], pushes="off", episodes=2, num_envs=2, walker=run)
    assert gated["walker"] == str(run) and gated["episodes"] == 2
    assert 0.0 < gated["walker_rate"] < 1.0  # the forward file is the walker's, the still one the student's
    alone = evaluate_tracking(student, commands=[still], pushes="off", episodes=1, num_envs=1, walker=run)
    assert alone["walker_rate"] == 0.0
    with pytest.raises(ValueError, match=r"--walker .*student.*expected a walker"):
        evaluate_tracking(student, commands=[forward], pushes="off", episodes=1, num_envs=1, walker=student)
    assert play_main(["--policy", str(student), "--walker", str(run), "--keyboard", "--headless", "--steps", "20",
                      "--keys", "0:W,1:W"]) == 0

    clip = save_motion(standing_clip(np.full(100, 0.757), "stand"), tmp_path / "stand.npz")
    on_clip = evaluate_tracking(student, [clip], pushes="off", episodes=1, num_envs=1, walker=run)
    assert on_clip["walker"] == str(run) and on_clip["walker_rate"] == 0.0  # a clip standing still: the student's

    # the gate as one graph: the runtime gate and the exported module act alike, onnxruntime as torch
    s_ckpt, s_cfg = load_tracking_run(student)
    env = make_eval_env(s_cfg, [clip], "off", 3, 0)
    env.reset(seed=0)
    obs = env.observations()
    obs["command_ee"][:, 0] = [0.0, 0.1, 0.4]  # shares 0, 0.5, 1
    runtime = load_controller(s_ckpt, s_cfg, env, walker_run=gate_runs(s_ckpt, s_cfg, run)[1])(obs)
    module, meta = gated_policy(student, run)
    with torch.no_grad():
        exported = module(torch.from_numpy(obs["proprio"]).float(), torch.from_numpy(obs["command_ee"]).float())
    np.testing.assert_allclose(exported.numpy(), runtime, atol=1e-5)
    assert np.abs(runtime[0] - runtime[2]).max() > 1e-3  # the student and the walker differ
    out = export_onnx(student, tmp_path / "gated.onnx", walker=run)
    assert out["max_abs_diff"] <= 1e-5 and meta["gate"]["walker"] == str(load_tracking_run(run)[0])
    assert read_metadata(tmp_path / "gated.onnx")["policy_hz"] == 50


def test_a_gated_scorecard_runs_the_walking_lines_through_the_gate(walker_run, tmp_path):
    """``ceer-eval scorecard --walker``: the evaluations run the gate (its ONNX graph in the deployment
    loop); a saved result is reused only for the same walker."""
    from ceer_rl.scorecard import plan, run_all

    walk_clip = tmp_path / "walk.npz"
    from ceer_envs.motion import save_motion
    from ceer_rl.eval import standing_clip

    save_motion(standing_clip(np.full(60, 0.757), "walk"), walk_clip)
    out = tmp_path / "card"
    evals = [e for e in plan([walk_clip], [walk_clip], out, 1, 0) if "walking" in e.name]
    log = []
    results = run_all(evals, SHIPPED_STUDENT, out, 1, log=log.append, walker=walker_run)
    assert list(results) == ["walking-off", "sim2sim-walking-off"]
    assert results["walking-off"]["walker"] == str(walker_run) and "walker_rate" in results["walking-off"]
    assert Path(results["sim2sim-walking-off"]["policy"]) == out / "gated.onnx"
    log.clear()
    run_all(evals, SHIPPED_STUDENT, out, 1, log=log.append, walker=walker_run)
    assert all("done before" in line for line in log)
    log.clear()
    run_all(evals[:1], SHIPPED_STUDENT, out, 1, log=log.append)  # without the walker: not the same evaluation
    assert "done before" not in log[0]


@pytest.fixture(scope="module")
def clocked_walker_run(tmp_path_factory):
    """A walker as ``stage=walker`` trains it (the gait clock, the expert's imitation) of one
    iteration: its run folder."""
    import subprocess
    import sys

    run = tmp_path_factory.mktemp("clocked") / "run"
    train = [sys.executable, "-m", "ceer_rl.train", "stage=walker", f"run_dir={run}", "ship.average_saves=1",
             "max_iterations=1", "env.num_envs=4", "env.sim_threads=1", "algo.num_steps_per_env=4",
             "algo.actor.hidden_dims=[16]", "algo.critic.hidden_dims=[16]"]
    proc = subprocess.run(train, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return run


def test_a_clocked_walker_runs_alone_through_the_gate_and_in_its_graph(clocked_walker_run, tmp_path):
    """A walker that reads the gait clock: evaluated alone in the student's task, gated in
    ``ceer-eval``, exported with the clock as a third input whose graph acts as the runtime gate,
    and run by the deployment loop, which computes the clock from its own time."""
    import onnx
    import torch

    from ceer_envs.motion import save_motion
    from ceer_rl.deploy.contract import StudentContract, read_metadata
    from ceer_rl.deploy.sim2sim import sim2sim
    from ceer_rl.eval import (
        evaluate_tracking,
        gate_runs,
        load_controller,
        load_tracking_run,
        make_eval_env,
        standing_clip,
    )
    from ceer_rl.export import export_onnx, gated_policy

    run, student = clocked_walker_run, SHIPPED_STUDENT
    forward = _command_file(tmp_path / "forward.csv", 0.3)
    alone = evaluate_tracking(run, commands=[forward], pushes="off", episodes=1, num_envs=1)
    assert alone["frames"] > 0
    gated = evaluate_tracking(student, commands=[forward], pushes="off", episodes=1, num_envs=1, walker=run)
    assert gated["walker_rate"] > 0.0

    s_ckpt, s_cfg = load_tracking_run(student)
    cfg, walker_run = gate_runs(s_ckpt, s_cfg, run)
    assert cfg.task.observations.gait_clock_period_s == 1.0 and not s_cfg.task.observations.get("gait_clock_period_s")
    clip = save_motion(standing_clip(np.full(100, 0.757), "stand"), tmp_path / "stand.npz")
    env = make_eval_env(cfg, [clip], "off", 3, 0)
    env.reset(seed=0)
    for _ in range(7):  # the clock at 0.14 s
        env.step(np.zeros((3, 29)))
    obs = env.observations()
    obs["command_ee"][:, 0] = [0.0, 0.1, 0.4]  # shares 0, 0.5, 1
    runtime = load_controller(s_ckpt, cfg, env, walker_run=walker_run)(obs)
    module, meta = gated_policy(student, run)
    assert meta["inputs"]["gait_clock"] == [1, 2] and meta["gait_clock_period_s"] == 1.0
    with torch.no_grad():
        exported = module(*(torch.from_numpy(obs[k]).float() for k in ("proprio", "command_ee", "gait_clock")))
    np.testing.assert_allclose(exported.numpy(), runtime, atol=1e-5)
    obs["gait_clock"] *= -1.0  # half a period on: the walker acts otherwise, the student alike
    with torch.no_grad():
        shifted = module(*(torch.from_numpy(obs[k]).float() for k in ("proprio", "command_ee", "gait_clock")))
    np.testing.assert_allclose(shifted.numpy()[0], exported.numpy()[0], atol=1e-6)
    assert np.abs(shifted.numpy()[2] - exported.numpy()[2]).max() > 1e-4

    out = export_onnx(student, tmp_path / "gated.onnx", walker=run)
    assert out["max_abs_diff"] <= 1e-5
    assert [i.name for i in onnx.load(str(tmp_path / "gated.onnx")).graph.input] == ["proprio", "command_ee",
                                                                                     "gait_clock"]
    assert read_metadata(tmp_path / "gated.onnx")["gait_clock_period_s"] == 1.0
    assert StudentContract.read(tmp_path / "gated.onnx").gait_clock_period_s == 1.0
    result = sim2sim(tmp_path / "gated.onnx", commands=[forward], pushes="off", episodes=1)
    assert result["episodes"] == 1 and "root_disp_err_m" in result
    # a contract whose clock input and period disagree is refused, naming both
    meta = read_metadata(tmp_path / "gated.onnx")
    del meta["gait_clock_period_s"]
    with pytest.raises(ValueError, match="'inputs' has 'gait_clock' but 'gait_clock_period_s' is None"):
        StudentContract.from_metadata(meta, tmp_path / "gated.onnx")


def test_the_gait_report_holds_each_command(walker_run, tmp_path):
    """``ceer-eval gait``: one world per held command, the walker's own task without pushes; what it
    reports of each; a bad command or a policy that is not a walker is refused by name."""
    from ceer_rl.eval import main as eval_main
    from ceer_rl.gait_report import gait_report, parse_command

    result = gait_report(walker_run, ((0.0, 0.0, 0.0), (0.4, 0.0, 0.0)), seconds=1.2, settle_s=0.2)
    assert [r["command"] for r in result["commands"]] == [[0.0, 0.0, 0.0], [0.4, 0.0, 0.0]]
    for r in result["commands"]:
        assert r["fell_at_s"] is None or 0.0 < r["fell_at_s"] <= 1.2
        if r["seconds"]:
            assert 0.0 <= r["single_support_share"] + r["flight_share"] <= 1.0
    with pytest.raises(ValueError, match=r"--commands '0.5,0': expected VX,VY,YAW_RATE"):
        parse_command("0.5,0")
    with pytest.raises(ValueError, match=r"expected a walker"):
        gait_report(SHIPPED_STUDENT, seconds=1.0, settle_s=0.1)
    # a command that starts with a minus goes as --commands=..., and repeated ones add up
    assert eval_main(["gait", "--policy", str(walker_run), "--commands", "0.3,0,0", "--commands=-0.3,0,0",
                      "--seconds", "1", "--settle-s", "0.2", "--out", str(tmp_path)]) == 0
    written = json.loads((tmp_path / "gait.json").read_text())
    assert [r["command"] for r in written["commands"]] == [[0.3, 0.0, 0.0], [-0.3, 0.0, 0.0]]
    assert eval_main(["gait", "--policy", str(walker_run), "--commands", "fast"]) == 1


def test_held_joints_stay_at_the_default_pose_and_bad_names_are_refused():
    from ceer_envs.tasks.walk import UPPER_BODY_JOINTS
    from ceer_robots.g1 import JOINT_NAMES

    env = make_vec_env(WALK, num_envs=2, seed=0, nthread=1,
                       task={"pushes": {"speed_m_s": 0.0}, "randomization": {"enabled": False},
                             "held_joints": list(UPPER_BODY_JOINTS)})
    held = [JOINT_NAMES.index(j) for j in UPPER_BODY_JOINTS]
    env.step_inplace(np.full((2, 29), 0.7, np.float32))
    assert np.all(env.action[:, held] == 0.0) and np.all(env.action[:, :12] == np.float32(0.7))
    np.testing.assert_allclose(env.sim.ctrl[:, held], np.tile(env.default_joint_pos[held], (2, 1)))
    env.step_inplace(np.full((2, 29), -0.7, np.float32))
    assert np.all(env.prev_action[:, held] == 0.0)  # the action-rate penalty sees no change there
    with pytest.raises(ValueError, match=r"task.held_joints: \['left_elbow'\] are not joints of the G1"):
        make_vec_env(WALK, num_envs=1, seed=0, nthread=1, task={"held_joints": ["left_elbow"]})


def test_the_swing_height_is_paid_from_both_sides_of_its_target():
    env = make_vec_env(WALK, num_envs=2, seed=0, nthread=1, task={"pushes": {"speed_m_s": 0.0}})
    feet = env.components[loco.FEET]
    z = state.body_pos_w(env)[:, _ids(env, FEET_BODIES), 2]
    # world 0: the left foot 3 cm up, the right 13 cm: 0.05 m short and 0.05 m over, both in the air
    feet.stand_height_m = z[0] - np.array([0.03, 0.13])
    feet.contact[:] = [[False, False], [True, False]]
    got = loco.feet_swing_height_l2(env, height_m=0.08)
    np.testing.assert_allclose(got[0], 0.05**2 + 0.05**2, atol=1e-12)
    right_1 = z[1, 1] - feet.stand_height_m[1]  # world 1: the right foot alone swings
    np.testing.assert_allclose(got[1], (right_1 - 0.08) ** 2, atol=1e-12)


def test_the_joint_columns_of_a_group_are_each_history_steps_values():
    env = make_vec_env(WALK, num_envs=1, seed=0, nthread=1)
    layout = {t["term"]: t for t in env.observation_layout()["proprio"]}
    pos, act = layout["joint_pos_rel"], layout["last_action"]
    assert (pos["history"], act["history"]) == (3, 2)
    expected = [pos["start"] + h * 29 + j for h in range(3) for j in (12, 28)]
    expected += [act["start"] + h * 29 + j for h in range(2) for j in (12, 28)]
    np.testing.assert_array_equal(env.joint_columns("proprio", [12, 28]), expected)
    assert env.joint_columns("command_ee", [12]).size == 0  # no per-joint term there
    with pytest.raises(ValueError, match="no observation group 'props'"):
        env.joint_columns("props", [0])


def test_a_shipped_walker_has_no_optimizer_and_plays(clocked_walker_run, tmp_path):
    """``python -m ceer_rl.ship`` of a walker run: no optimizer state (nor the expert, which no
    checkpoint keeps), a card, and the folder plays as the run did."""
    from ceer_envs.atomic import write_json_atomic
    from ceer_rl.eval import evaluate_tracking
    from ceer_rl.gait_report import gait_report
    from ceer_rl.rsl_adapter import load_checkpoint
    from ceer_rl.ship import ship

    forward = _command_file(tmp_path / "forward.csv", 0.3)
    # (the shipped student's: it stands through the file, so it has root frames; the card pools any results)
    result = evaluate_tracking(SHIPPED_STUDENT, commands=[forward], pushes="off", episodes=1, num_envs=1)
    assert result["root_frames"] > 0
    write_json_atomic(tmp_path / "results.json", result)
    out = tmp_path / "walker"
    card = ship(clocked_walker_run, out, [tmp_path / "results.json"])
    # a command file's evaluation: the card's table gives the root against the command's too
    text = (out / "CARD.md").read_text()
    assert "root displacement error m | root yaw error rad |" in text
    assert f"{result['root_disp_err_m']:.3f} | {result['root_yaw_err_rad']:.3f} |" in text
    state = load_checkpoint(out / "model.pt")
    assert "optimizer_state_dict" not in state and "teacher_state_dict" not in state
    assert {"actor_state_dict", "critic_state_dict"} <= set(state)
    assert card["stage"] == "walker" and (out / "CARD.md").is_file() and (out / "config.yaml").is_file()
    assert "ceer-train stage=walker" in card["reproduce"]
    result = gait_report(out, ((0.3, 0.0, 0.0),), seconds=0.6, settle_s=0.2)
    assert result["commands"][0]["command"] == [0.3, 0.0, 0.0]
