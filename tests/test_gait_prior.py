"""The walker's actor with the gait clock's swing pattern built in (``ceer_rl.gait_prior``): the
prior's hand-worked values, its gate on the command, its mirror, its ONNX form and its config."""

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from ceer_envs import mirror as mir
from ceer_envs.command import root_motion_from_velocity
from ceer_envs.mdp import gait
from ceer_envs.tasks.walk import UPPER_BODY_JOINTS
from ceer_rl.gait_prior import GaitPriorActor, swing_lift_of_clock
from ceer_robots.g1 import JOINT_NAMES

A = len(JOINT_NAMES)
LEFT = [JOINT_NAMES.index(n) for n in gait.LEG_SWING_JOINTS[0]]
RIGHT = [JOINT_NAMES.index(n) for n in gait.LEG_SWING_JOINTS[1]]
GROUPS = {"actor": ["proprio", "command_ee", "gait_clock"]}
GAUSSIAN = {"class_name": "GaussianDistribution", "init_std": 0.5, "std_type": "scalar"}


def _obs(phase: np.ndarray, root_x: np.ndarray) -> TensorDict:
    n = len(phase)
    command = torch.zeros(n, 16)
    command[:, 0] = torch.as_tensor(root_x, dtype=torch.float32)
    clock = torch.as_tensor(np.stack([np.sin(2 * np.pi * phase), np.cos(2 * np.pi * phase)], -1), dtype=torch.float32)
    return TensorDict({"proprio": torch.randn(n, 5), "command_ee": command, "gait_clock": clock}, batch_size=[n])


def _actor(scale: float = 0.5, **kw) -> GaitPriorActor:
    torch.manual_seed(0)
    swing = (gait.swing_offsets_rad(0.3) / scale).tolist()
    return GaitPriorActor(_obs(np.zeros(1), np.zeros(1)), GROUPS, "actor", A, hidden_dims=[8], obs_normalization=True,
                          distribution_cfg=GAUSSIAN, swing_action=swing, stance_share=0.6, **kw)


def test_the_lift_of_the_clock_is_the_schedules_lift():
    t = np.linspace(0.0, 3.0, 301)
    lift = swing_lift_of_clock(torch.from_numpy(gait.gait_clock_features(t, 0.8)), 0.6).numpy()
    np.testing.assert_allclose(lift, gait.swing_lift(t, 0.8, 0.6), atol=1e-9)


def test_the_mean_is_the_mlp_plus_the_swing_pattern_while_the_command_travels():
    actor = _actor(scale=0.5)
    # phase 0.8: the left foot halfway through its swing (lift 1), the right (0.3) in stance;
    # phase 0.3: the right foot (0.8) at its peak; phase 0.7: the left at a quarter, lift sin(pi/4)
    obs = _obs(np.array([0.8, 0.3, 0.7, 0.8]), np.array([0.2, -0.1, 0.2, 0.0]))
    with torch.no_grad():
        prior = (actor(obs) - actor.mlp(actor.get_latent(obs))).numpy()
    peak = np.array([-0.3, 0.6, -0.3]) / 0.5  # (hip pitch, knee, ankle pitch) in action units
    expected = np.zeros((4, A))
    expected[0, LEFT] = peak
    expected[1, RIGHT] = peak
    expected[2, LEFT] = np.sin(np.pi / 4) * peak
    np.testing.assert_allclose(prior, expected, atol=1e-5)  # row 3: the command stands still, no prior


def test_a_turn_on_the_spot_travels_and_the_samples_centre_on_the_mean():
    actor = _actor()
    obs = _obs(np.array([0.8, 0.8]), np.zeros(2))
    obs["command_ee"][0, 3] = 0.5  # yaw alone
    obs["command_ee"][1, 2] = 0.75  # a height alone stands still
    with torch.no_grad():
        prior = (actor(obs) - actor.mlp(actor.get_latent(obs))).numpy()
        samples = torch.stack([actor(obs, stochastic_output=True) for _ in range(400)]).mean(0)
        mean = actor(obs)
    assert np.abs(prior[0, LEFT]).min() > 0.5 and np.abs(prior[1]).max() == 0.0
    assert torch.allclose(samples, mean, atol=0.1)


def test_the_prior_mirrors_with_the_clock():
    """The mirrored clock is half a period on: the other foot swings, so the prior of the
    mirrored clock is the mirror of the prior."""
    actor = _actor()
    phase = np.random.default_rng(0).uniform(0.0, 1.0, 64)
    obs = _obs(phase, np.full(64, 0.3))
    perm, sign = mir.action_mirror()
    clock = obs["gait_clock"]
    prior = actor.prior(clock, obs["command_ee"]).numpy()
    mirrored = actor.prior(-clock, obs["command_ee"]).numpy()
    np.testing.assert_allclose(mirrored, mir.apply(prior, (perm, sign)), atol=1e-5)


def _strided_actor() -> GaitPriorActor:
    return _actor(scale=0.5, stride_action=(gait.stride_offsets_per_rad() / 0.5).tolist(), period_s=0.8,
                  stride_leg_length_m=0.6)


def test_the_stride_is_the_envs_stride_of_the_commands_velocity_and_it_mirrors():
    """The actor reads the velocity back from the command's arc: its pattern is the env's swing
    plus stride (``ceer_envs.mdp.gait``) for the commanded velocity, in action units; the pattern of
    the mirrored clock and command is the mirror of the pattern."""
    actor, rng, n = _strided_actor(), np.random.default_rng(2), 48
    t = rng.uniform(0.0, 4.0, n)
    velocity = np.c_[rng.uniform(-1.6, 1.2, n), rng.uniform(-0.4, 0.4, n), rng.uniform(-1.2, 1.2, n)]
    command = torch.zeros(n, 16)
    command[:, [0, 1, 3]] = torch.as_tensor(root_motion_from_velocity(velocity[:, :2], velocity[:, 2]),
                                            dtype=torch.float32)
    clock = torch.as_tensor(gait.gait_clock_features(t, 0.8), dtype=torch.float32)
    cfg = gait.GaitCfg(stride_leg_length_m=0.6)
    expected = (gait.swing_lift(t, 0.8, 0.6) @ gait.swing_offsets_rad(0.3)
                + gait.stride_offsets_rad(t, velocity, 0.8, cfg)) / 0.5
    with torch.no_grad():
        pattern = actor.prior(clock, command).numpy()
        mirrored_command = torch.as_tensor(mir.apply(command.numpy(), mir.ee_root_command(16)), dtype=torch.float32)
        mirrored = actor.prior(-clock, mirrored_command).numpy()
    np.testing.assert_allclose(pattern, expected, atol=2e-5)
    assert np.abs(pattern[:, [JOINT_NAMES.index("left_hip_yaw_joint")]]).max() > 0.1  # the stride is in it
    np.testing.assert_allclose(mirrored, mir.apply(pattern, mir.action_mirror()), atol=2e-5)
    with pytest.raises(ValueError, match=r"stride_action has shape \(2, 29\); expected \(3, 2, 29\)"):
        _actor(stride_action=gait.swing_offsets_rad(0.3).tolist())
    with pytest.raises(ValueError, match="stride_leg_length_m 0.6, period_s 0.0; expected .* the clock's period > 0"):
        _actor(stride_leg_length_m=0.6)


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_the_export_form_adds_the_same_prior_and_onnxruntime_agrees(tmp_path):
    import onnxruntime as ort

    actor = _strided_actor()
    obs = _obs(np.random.default_rng(1).uniform(0.0, 1.0, 16), np.r_[np.zeros(8), np.full(8, 0.3)])
    obs["command_ee"][8:, 3] = torch.linspace(-1.0, 1.0, 8)  # turning too
    module = actor.as_onnx().eval()
    flat = torch.cat([obs[g] for g in GROUPS["actor"]], dim=-1)
    with torch.no_grad():
        expected = actor(obs).numpy()
        np.testing.assert_allclose(module(flat).numpy(), expected, atol=1e-6)
    path = tmp_path / "walker.onnx"
    torch.onnx.export(module, (flat[:1],), str(path), input_names=["obs"], output_names=["actions"],
                      dynamic_axes={"obs": {0: "batch"}}, dynamo=False)
    got = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"]).run(None, {"obs": flat.numpy()})[0]
    np.testing.assert_allclose(got, expected, atol=1e-5)


def test_bad_settings_are_refused_by_name():
    with pytest.raises(ValueError, match=r"swing_action has shape \(0,\); expected \(2, 29\)"):
        GaitPriorActor(_obs(np.zeros(1), np.zeros(1)), GROUPS, "actor", A, swing_action=None)
    with pytest.raises(ValueError, match=r"the prior reads \['gait_clock'\]"):
        GaitPriorActor(_obs(np.zeros(1), np.zeros(1)), {"actor": ["proprio", "command_ee"]}, "actor", A,
                       swing_action=gait.swing_offsets_rad(0.3).tolist())


def test_held_actions_have_a_zero_mean_in_torch_and_in_the_export_form():
    held = list(range(12, A))  # the waist and arms
    actor = _actor(held_actions=held)
    obs = _obs(np.random.default_rng(2).uniform(0.0, 1.0, 8), np.full(8, 0.3))
    with torch.no_grad():
        mean = actor(obs).numpy()
        flat = torch.cat([obs[g] for g in GROUPS["actor"]], dim=-1)
        exported = actor.as_onnx().eval()(flat).numpy()
        free = _actor()(obs).numpy()  # the same weights (seed 0) holding nothing
    assert np.all(mean[:, held] == 0.0) and np.all(exported[:, held] == 0.0)
    np.testing.assert_allclose(mean[:, :12], free[:, :12], atol=1e-6)
    np.testing.assert_allclose(exported, mean, atol=1e-6)
    assert np.abs(free[:, held]).max() > 0.0
    with pytest.raises(ValueError, match=r"held_actions \[29\]; expected indices of the 29 actions"):
        _actor(held_actions=[A])


def test_a_bounded_residual_is_squashed_while_the_command_travels_alone():
    knee = JOINT_NAMES.index("left_knee_joint")
    bound = np.zeros(A)
    bound[knee] = 0.2
    actor = _actor(residual_bound=bound.tolist())
    with torch.no_grad():
        actor.mlp[-1].bias[knee] = 3.0  # far past the bound
        obs = _obs(np.array([0.1, 0.1]), np.array([0.2, 0.0]))  # phase 0.1: both feet down, no pattern
        raw = actor.mlp(actor.get_latent(obs))
        mean = actor(obs)
        exported = actor.as_onnx().eval()(torch.cat([obs[g] for g in GROUPS["actor"]], dim=-1))
    np.testing.assert_allclose(mean[0, knee], 0.2 * np.tanh(raw[0, knee].item() / 0.2), atol=1e-6)
    assert 0.19 < mean[0, knee] <= 0.2 and raw[0, knee] > 2.0
    np.testing.assert_allclose(mean[1], raw[1], atol=1e-6)  # standing still: the MLP's own
    others = [i for i in range(A) if i != knee]
    np.testing.assert_allclose(mean[0, others], raw[0, others], atol=1e-6)
    np.testing.assert_allclose(exported, mean, atol=1e-6)
    with pytest.raises(ValueError, match="residual_bound .*expected 29 bounds >= 0"):
        _actor(residual_bound=[-1.0] * A)


def test_the_adapter_resolves_the_prior_in_the_envs_action_units():
    from hydra import compose, initialize_config_module

    from ceer_rl.config import make_env, runner_cfg
    from ceer_rl.rsl_adapter import make_runner, resolve_gait_prior

    with initialize_config_module(config_module="ceer_conf", version_base=None):
        cfg = compose("config", overrides=["experiment=gait_clock", "env.sim_threads=1"])
    train = runner_cfg(cfg)
    assert train["actor"]["class_name"] == "ceer_rl.gait_prior:GaitPriorActor"
    bounds = {f"{s}_{j}_joint": 0.3 if j == "knee" else 0.2 for s in ("left", "right")
              for j in ("hip_pitch", "knee", "ankle_pitch")}
    assert train["actor"]["gait_prior"] == {"swing_amplitude_rad": cfg.task.gait.swing_amplitude_rad,
                                            "stance_share": cfg.task.gait.stance_share,
                                            "residual_bound_rad": bounds,
                                            "stride_leg_length_m": 0.6, "period_s": 0.8}
    env = make_env(cfg, num_envs=2, seed=0)
    resolved = resolve_gait_prior(train, env)
    swing = np.array(resolved["actor"]["swing_action"])
    np.testing.assert_allclose(swing * env.action_scale, gait.swing_offsets_rad(0.3), atol=1e-12)
    assert "gait_prior" not in resolved["actor"] and "gait_prior" in train["actor"]  # a copy
    actor = make_runner(env, train, log_dir=None, quiet=True).alg.get_policy()
    assert isinstance(actor, GaitPriorActor) and actor.prior.stance_share == 0.6
    assert (actor.prior.leg_length_m, actor.prior.period_s) == (0.6, 0.8)
    np.testing.assert_allclose(np.array(resolved["actor"]["stride_action"]) * env.action_scale,
                               gait.stride_offsets_per_rad(), atol=1e-12)
    knees = [JOINT_NAMES.index("left_knee_joint"), JOINT_NAMES.index("right_knee_joint")]
    bound = np.array(resolved["actor"]["residual_bound"])
    np.testing.assert_allclose(bound[knees] * env.action_scale[knees], [0.3, 0.3], atol=1e-12)
    assert np.count_nonzero(bound) == 6
    # it acts on the legs alone: the env drops the waist's and arms' actions, the actor's mean there is 0
    upper = [JOINT_NAMES.index(j) for j in UPPER_BODY_JOINTS]
    assert list(cfg.task.held_joints) == list(UPPER_BODY_JOINTS) and list(env.held_action_ids) == upper
    assert resolved["actor"]["held_actions"] == upper and "held_joints" not in resolved["actor"]
    np.testing.assert_array_equal(actor.prior.free_actions.numpy(), np.isin(np.arange(A), upper, invert=True))
    # nor does it read them: the held joints' positions and last actions in proprio change nothing
    assert resolved["actor"]["ignored_inputs"] == env.joint_columns("proprio", upper).tolist()
    obs = TensorDict({g: torch.from_numpy(v.copy()) for g, v in env.observations().items()}, batch_size=[2])
    obs["command_ee"][:, 0] = 0.2
    moved = obs.clone()
    moved["proprio"][:, env.joint_columns("proprio", upper)] += 0.5
    with torch.no_grad():
        torch.testing.assert_close(actor(moved), actor(obs))
        moved["proprio"][:, env.joint_columns("proprio", [0])] += 0.5  # a leg joint is read
        assert not torch.allclose(actor(moved), actor(obs))

    unheld = {**train, "actor": {k: v for k, v in train["actor"].items() if k != "held_joints"}}
    with pytest.raises(ValueError, match=r"task.held_joints holds \['waist_yaw_joint'.*which the actor does not"):
        resolve_gait_prior(unheld, env)
    misnamed = {**train, "actor": {**train["actor"], "held_joints": ["left_elbow"]}}
    with pytest.raises(ValueError, match=r"algo.actor.held_joints: \['left_elbow'\] are not joints of the G1"):
        resolve_gait_prior(misnamed, env)

    unbounded = {**train["actor"]["gait_prior"], "residual_bound_rad": {"left_knee": 0.3}}
    with pytest.raises(ValueError, match=r"residual_bound_rad.left_knee: 0.3; expected a G1 joint's name"):
        resolve_gait_prior({**train, "actor": {**train["actor"], "gait_prior": unbounded}}, env)
    periodless = {k: v for k, v in train["actor"]["gait_prior"].items() if k != "period_s"}
    with pytest.raises(ValueError, match=r"gait_prior.period_s: missing; a stride \(stride_leg_length_m 0.6\)"):
        resolve_gait_prior({**train, "actor": {**train["actor"], "gait_prior": periodless}}, env)
    bad = {**train, "actor": {**train["actor"], "gait_prior": {"swing_amplitude_rad": 0.3}}}
    with pytest.raises(ValueError, match="algo.actor.gait_prior: .*expected swing_amplitude_rad"):
        resolve_gait_prior(bad, env)
    plain = {**train, "actor": {**train["actor"], "class_name": "MLPModel"}}
    with pytest.raises(ValueError, match="algo.actor.gait_prior is for ceer_rl.gait_prior:GaitPriorActor"):
        resolve_gait_prior(plain, env)
    plain_held = {**train, "actor": {k: v for k, v in plain["actor"].items() if k != "gait_prior"}}
    with pytest.raises(ValueError, match="algo.actor.held_joints is for ceer_rl.gait_prior:GaitPriorActor"):
        resolve_gait_prior(plain_held, env)
    bare = {**train, "actor": {k: v for k, v in train["actor"].items() if k != "gait_prior"}}
    with pytest.raises(ValueError, match="GaitPriorActor needs gait_prior"):
        resolve_gait_prior(bare, env)


def test_the_leg_pattern_targets_are_the_default_pose_plus_the_offsets():
    lift = np.array([[1.0, 0.0], [0.0, 0.5]])
    offsets = lift @ gait.swing_offsets_rad(0.3)
    assert offsets.shape == (2, A)
    np.testing.assert_allclose(offsets[0, LEFT], [-0.3, 0.6, -0.3])
    np.testing.assert_allclose(offsets[1, RIGHT], [-0.15, 0.3, -0.15])
    assert np.count_nonzero(offsets) == 6
