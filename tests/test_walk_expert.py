"""The walker's locomotion expert: its observation group (``ceer_envs.mdp.loco_expert``), its ONNX
file read into an rsl-rl teacher (``ceer_rl.walk_expert``), and the pinned expert walking here."""

import json
import math

import numpy as np
import pytest

from ceer_envs import mirror as mir
from ceer_envs.mdp import loco_expert as lx
from ceer_envs.mdp import observations as obs
from ceer_envs.mdp import state
from ceer_envs.mdp import velocity_command as vcmd
from ceer_envs.mdp.randomization import RandomizationCfg
from ceer_envs.registry import make_vec_env
from ceer_envs.tasks.common import ObservationsCfg
from ceer_envs.tasks.walk import WalkTaskCfg
from ceer_rl import walk_expert
from ceer_robots.g1 import JOINT_DRIVES, JOINT_NAMES

onnx = pytest.importorskip("onnx")
ort = pytest.importorskip("onnxruntime")

WALK = "CEER/G1Walk-v0"


def test_expert_phase_runs_on_the_gait_clock_and_stands_still():
    moving = np.array([[0.5, 0.0, 0.0]] * 4)
    t = np.array([0.0, 0.25, 0.5, 0.9])
    phase = lx.expert_phase(t, 1.0, moving)
    # left 2 pi t wrapped to [-pi, pi), the right half a cycle on
    np.testing.assert_allclose(phase[:, 0], [0.0, math.pi / 2, -math.pi, -0.2 * math.pi], atol=1e-12)
    np.testing.assert_allclose(phase[:, 1], [-math.pi, -math.pi / 2, 0.0, 0.8 * math.pi], atol=1e-12)
    # on a 2-s clock a quarter second is an eighth of a cycle
    np.testing.assert_allclose(lx.expert_phase(np.array([0.25]), 2.0, moving[:1])[0], [math.pi / 4, -3 * math.pi / 4])
    still = np.array([[0.0, 0.0, 0.0], [0.005, 0.005, 0.005], [0.0, 0.0, 0.02], [0.0, 0.02, 0.0]])
    phase = lx.expert_phase(np.full(4, 0.3), 1.0, still)
    np.testing.assert_allclose(phase[:2], math.pi)  # under 0.01 in both: the expert's stance
    assert np.all(phase[2:, 0] != math.pi)  # a turn or a step is not still


def _walk_env(num_envs=3, randomized=True):
    cfg = WalkTaskCfg(loco_expert=True, observations=ObservationsCfg(gait_clock_period_s=1.0, imu_history=25),
                      randomization=RandomizationCfg(enabled=randomized))
    return make_vec_env(WALK, num_envs=num_envs, task=cfg, seed=0, obs_noise=False)


def test_the_group_is_the_experts_input_in_its_order_and_units():
    env = _walk_env()
    env.reset(seed=0)
    comp = vcmd.velocity_command_of(env)
    comp.hold(np.array([[0.6, -0.2, 0.3], [0.0, 0.0, 0.0], [-1.6, 0.1, 1.4]]))
    rng = np.random.default_rng(1)
    for _ in range(3):
        env.step_inplace(rng.uniform(-0.5, 0.5, (3, 29)))
    layout = env.observation_layout()[lx.LOCO_EXPERT]
    names = [t["term"] for t in layout]
    assert names == sorted(names)  # the expert concatenates its terms alphabetically
    assert layout[-1]["stop"] == walk_expert.INPUT_WIDTH
    o = env.observations()[lx.LOCO_EXPERT]
    cols = {t["term"]: slice(t["start"], t["stop"]) for t in layout}
    np.testing.assert_allclose(o[:, cols["actions"]], obs.last_action(env) * env.action_scale / 0.25, rtol=1e-6)
    np.testing.assert_allclose(o[:, cols["base_ang_vel"]], 0.25 * state.root_ang_vel_b(env), rtol=1e-6, atol=1e-7)
    q_rel = state.joint_pos(env) - env.default_joint_pos
    np.testing.assert_allclose(o[:, cols["dof_pos"]], q_rel, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(o[:, cols["dof_vel"]], 0.05 * state.joint_vel(env), rtol=1e-6, atol=1e-7)
    # the command as it drives the env, clipped to the expert's range (the third world's -1.6 and 1.4)
    assert comp.velocity[2, 0] < -1.0 and comp.velocity[2, 2] > 1.0
    np.testing.assert_allclose(o[:, cols["command_lin_vel"]], np.clip(comp.velocity[:, :2], -1, 1), rtol=1e-6)
    np.testing.assert_allclose(o[:, cols["command_ang_vel"]], np.clip(comp.velocity[:, 2:], -1, 1), rtol=1e-6)
    np.testing.assert_allclose(o[2, cols["command_lin_vel"]], [-1.0, comp.velocity[2, 1]], rtol=1e-6)
    t = env.episode_length * env.step_dt
    phase = lx.expert_phase(t, 1.0, comp.velocity)
    np.testing.assert_allclose(o[:, cols["sin_phase"]], np.sin(phase), atol=1e-6)
    np.testing.assert_allclose(o[:, cols["cos_phase"]], np.cos(phase), atol=1e-6)
    assert np.all(phase[1] == math.pi)  # the still world stands
    g = o[:, cols["projected_gravity"]]
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), 1.0, rtol=1e-5)


def test_the_groups_mirror_swaps_the_feet_and_flips_the_lateral_command():
    env = _walk_env(num_envs=1)
    perm, sign = env.obs_groups[lx.LOCO_EXPERT].mirror()
    layout = {t["term"]: t for t in env.observation_layout()[lx.LOCO_EXPERT]}
    x = np.arange(100, dtype=float) + 1.0
    m = sign * x[perm]
    for name in ("sin_phase", "cos_phase"):
        s = layout[name]["start"]
        np.testing.assert_array_equal(m[s:s + 2], [x[s + 1], x[s]])
    s = layout["command_lin_vel"]["start"]
    np.testing.assert_array_equal(m[s:s + 2], [x[s], -x[s + 1]])
    s = layout["command_ang_vel"]["start"]
    assert m[s] == -x[s]
    s = layout["dof_pos"]["start"]
    jp, js = mir.joints(29)
    np.testing.assert_array_equal(m[s:s + 29], js * x[s + jp])


def test_the_group_needs_the_clock():
    with pytest.raises(ValueError, match="task.loco_expert.*gait_clock_period_s"):
        WalkTaskCfg(loco_expert=True)  # no clock


# --------------------------------------------------------------------------- the ONNX expert
def _expert_onnx(path, *, ops="Elu", dof_names=JOINT_NAMES, kp=None, widths=(100, 512, 256, 128, 29), seed=0):
    """A small stand-in of the expert's file: an ELU MLP of random weights and its metadata."""
    from onnx import TensorProto, helper, numpy_helper

    rng = np.random.default_rng(seed)
    nodes, inits, x = [], [], "actor_obs"
    for k in range(len(widths) - 1):
        w = rng.normal(0, 1 / math.sqrt(widths[k]), (widths[k + 1], widths[k])).astype(np.float32)
        b = rng.normal(0, 0.1, widths[k + 1]).astype(np.float32)
        inits += [numpy_helper.from_array(w, f"w{k}"), numpy_helper.from_array(b, f"b{k}")]
        out = "action" if k == len(widths) - 2 else f"h{k}"
        nodes.append(helper.make_node("Gemm", [x, f"w{k}", f"b{k}"], [out + ("" if out == "action" else "_pre")],
                                      transB=1))
        if out != "action":
            nodes.append(helper.make_node(ops, [out + "_pre"], [out]))
            x = out
    inputs = [helper.make_tensor_value_info("actor_obs", TensorProto.FLOAT, [1, widths[0]])]
    outputs = [helper.make_tensor_value_info("action", TensorProto.FLOAT, [1, widths[-1]])]
    graph = helper.make_graph(nodes, "expert", inputs, outputs, inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    kp = [JOINT_DRIVES[j].kp for j in JOINT_NAMES] if kp is None else kp
    for key, value in (("dof_names", list(dof_names)), ("kp", kp), ("kd", [JOINT_DRIVES[j].kd for j in JOINT_NAMES])):
        entry = model.metadata_props.add()
        entry.key, entry.value = key, json.dumps(value)
    onnx.save(model, str(path))
    return path


def test_the_teacher_is_the_expert_in_the_envs_action_units(tmp_path):
    import torch

    path = _expert_onnx(tmp_path / "expert.onnx")
    scale = np.linspace(0.1, 0.9, 29)
    state = walk_expert.expert_state(path, scale)
    x = np.random.default_rng(2).normal(size=(5, 100)).astype(np.float32)
    sess = ort.InferenceSession(str(path))
    expert = np.concatenate([sess.run(None, {"actor_obs": x[i:i + 1]})[0] for i in range(5)])
    teacher = walk_expert.ExpertMLP()
    teacher.load_state_dict(state["actor_state_dict"], strict=True)
    assert not any(p.requires_grad for p in teacher.parameters())
    with torch.no_grad():
        ours = teacher(torch.from_numpy(x)).numpy()
    # the expert's joint target offset 0.25 a is the env's scale * action
    np.testing.assert_allclose(ours * scale, 0.25 * expert, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("bad, match", [
    ({"ops": "Relu"}, "graph ops"),
    ({"dof_names": JOINT_NAMES[::-1]}, "dof_names"),
    ({"kp": [50.0] * 29}, "metadata kp differs"),
    ({"widths": (100, 256, 256, 128, 29)}, "layer shapes"),
])
def test_an_expert_of_another_kind_is_refused_naming_the_file(tmp_path, bad, match):
    path = _expert_onnx(tmp_path / "other.onnx", **bad)
    with pytest.raises(ValueError, match=match) as err:
        walk_expert.read_expert(path)
    assert str(path) in str(err.value)


def test_bad_expert_names_and_files(tmp_path):
    with pytest.raises(ValueError, match="no such expert.*expert:holosoma_g1_loco"):
        walk_expert.expert_onnx_path("nope")
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not onnx")
    with pytest.raises(ValueError, match="not a readable ONNX file"):
        walk_expert.read_expert(junk)
    with pytest.raises(ValueError, match="action_scale"):
        walk_expert.expert_state(_expert_onnx(tmp_path / "e.onnx"), np.ones(12))


# --------------------------------------------------------------------------- the pinned expert
def test_the_pinned_expert_walks_here_through_the_group():
    """holosoma's PPO expert (fetched from its pinned wheel) on the env's group, 4 s per command
    without pushes: it stays up on all of them and moves the way it is told."""
    path = walk_expert.expert_onnx_path("holosoma_g1_loco")
    env = _walk_env(num_envs=4, randomized=False)
    env.reset(seed=0)
    cmds = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, 0.0], [-0.4, 0.0, 0.0], [0.0, 0.0, 0.8]])
    vcmd.velocity_command_of(env).hold(cmds)
    vcmd.velocity_command_of(env).timer_s[:] = 100.0
    import torch

    teacher = walk_expert.ExpertMLP()
    teacher.load_state_dict(walk_expert.expert_state(path, env.action_scale)["actor_state_dict"])

    def expert(x):
        with torch.no_grad():
            return teacher(torch.from_numpy(x)).numpy()

    fell, vel, steps = np.zeros(4, bool), np.zeros((4, 3)), 200
    for k in range(steps):
        env.step_inplace(expert(env.observations()[lx.LOCO_EXPERT]))
        fell |= env.terminated
        if k >= 50:
            vel[:, :2] += state.to_heading(env, state.root_lin_vel_w(env))[:, :2] / (steps - 50)
            vel[:, 2] += state.body_ang_vel_w(env)[:, 0, 2] / (steps - 50)
    assert not fell.any()
    assert abs(vel[0]).max() < 0.1  # stands
    assert vel[1, 0] > 0.3 and vel[2, 0] < -0.2 and vel[3, 2] > 0.5


# --------------------------------------------------------------------------- training from it
def _train_walker(run_dir, iterations, *extra):
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "ceer_rl.train", f"run_dir={run_dir}", f"max_iterations={iterations}",
           "stage=walker", "env.num_envs=4", "env.sim_threads=1", "algo.num_steps_per_env=4",
           "algo.save_interval=1", "algo.actor.hidden_dims=[16]", "algo.critic.hidden_dims=[16]",
           "schedule=[{start:0,set:{algo:{algorithm:{imitation:true,learning_rate:0.001}}}},{start:3,set:{}}]", *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_the_walker_imitates_the_expert_then_runs_ppo_and_resumes_in_its_stage(tmp_path):
    from ceer_rl.rsl_adapter import load_checkpoint

    run = tmp_path / "walker"
    first = _train_walker(run, 2)
    assert first.returncode == 0, first.stderr[-3000:]
    assert "initialised from expert:holosoma_g1_loco" in first.stdout
    assert "Mean imitation loss" in first.stdout and "Mean value loss" in first.stdout
    # the expert is a vendor file: checkpoints do not keep it, a resumed run reloads it from init_from
    saved = load_checkpoint(run / "model_1.pt")
    assert "teacher_state_dict" not in saved and "actor_state_dict" in saved and "critic_state_dict" in saved
    second = _train_walker(run, 5)
    assert second.returncode == 0, second.stderr[-3000:]
    assert "resumed from" in second.stdout and "(2 iterations done)" in second.stdout
    resumed_imitation, ppo = second.stdout.split("Learning iteration 3/")
    assert "Mean imitation loss" in resumed_imitation  # iteration 2 imitates the reloaded expert
    assert "Mean surrogate loss" in ppo and "Mean imitation loss" not in ppo  # PPO from iteration 3


def test_imitating_without_the_experts_group_is_refused_by_name(tmp_path):
    bad = _train_walker(tmp_path / "bad", 1, "task.loco_expert=false")
    assert bad.returncode != 0
    assert "no 'loco_expert' group, the expert's input (task.loco_expert: true)" in bad.stderr
