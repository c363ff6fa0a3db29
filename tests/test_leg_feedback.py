"""The legs' feedback pass (``ceer_rl.leg_feedback``): its targets, its columns, its mask, its loss."""

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from ceer_envs import make_vec_env
from ceer_envs.mdp import observations as obs_fn
from ceer_envs.mdp import tracking as trk
from ceer_rl.leg_feedback import LAYOUT_KEY, LegFeedbackPPO, feedback_targets, resolve_leg_feedback
from ceer_rl.rsl_adapter import make_runner
from ceer_robots.g1 import JOINT_NAMES

LEGS = [i for i, n in enumerate(JOINT_NAMES) if any(k in n for k in ("_hip_", "_knee_", "_ankle_"))]


def _cfg(**algorithm) -> dict:
    return {"num_steps_per_env": 2, "save_interval": 10,
            "obs_groups": {"actor": ["ref_joints", "proprio"], "critic": ["ref_joints", "proprio"]},
            "actor": {"class_name": "MLPModel", "hidden_dims": [16], "activation": "elu",
                      "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 0.5}},
            "critic": {"class_name": "MLPModel", "hidden_dims": [16], "activation": "elu"},
            "algorithm": {"class_name": "ceer_rl.leg_feedback:LegFeedbackPPO", "learning_rate": 1e-2,
                          "schedule": "fixed", **algorithm}}


@pytest.fixture(scope="module")
def track_env():
    env = make_vec_env("CEER/G1Track-v0", num_envs=4, seed=0, nthread=1)
    env.reset(seed=0)
    for _ in range(3):
        env.step_inplace(np.zeros((4, 29), dtype=np.float32))
    return env


def test_targets_shift_the_rollouts_action_by_the_joint_error_in_action_units():
    mu = torch.tensor([[0.1, 0.1]])
    q, q_ref = torch.tensor([[0.2, 0.0]]), torch.tensor([[0.3, 1.0]])
    scale = torch.tensor([0.5, 0.5])
    # 0.1 rad / 0.5 rad per unit = 0.2; 1.0 / 0.5 = 2, clipped to 0.5
    torch.testing.assert_close(feedback_targets(mu, q, q_ref, scale, 1.0, 0.5), torch.tensor([[0.3, 0.6]]))
    torch.testing.assert_close(feedback_targets(mu, q, q_ref, scale, 0.5, 0.5), torch.tensor([[0.2, 0.35]]))


def test_the_columns_read_the_legs_joints_and_the_references_from_the_envs_observations(track_env):
    cfg = _cfg()
    out = resolve_leg_feedback(cfg, track_env)
    assert LAYOUT_KEY not in cfg["algorithm"]  # a copy
    lay = out["algorithm"][LAYOUT_KEY]
    assert lay["joints"] == LEGS and len(LEGS) == 12
    obs = track_env.observations()
    np.testing.assert_allclose(obs["proprio"][:, lay["q"]],
                               obs_fn.joint_pos_rel(track_env)[:, LEGS], atol=0.1)  # the noise's 0.01 rad std
    np.testing.assert_allclose(obs["ref_joints"][:, lay["q_ref"]], trk.ref_joint_pos(track_env)[:, LEGS], rtol=1e-5)
    np.testing.assert_allclose(obs["ref_joints"][:, lay["dq_ref"]] / lay["dq_ref_scale"],
                               trk.ref_joint_vel(track_env)[:, LEGS], rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(lay["action_scale"], track_env.action_scale[LEGS])
    # another algorithm's config is left as it is; a pattern that matches no joint is refused
    plain = {**cfg, "algorithm": {"class_name": "PPO"}}
    assert resolve_leg_feedback(plain, track_env) == plain
    with pytest.raises(ValueError, match=r"leg_feedback_joints: 'elbow' matches none of the joints"):
        resolve_leg_feedback(_cfg(leg_feedback_joints="elbow"), track_env)


def test_a_task_without_the_references_is_refused():
    stand = make_vec_env("CEER/G1Stand-v0", num_envs=1, seed=0, nthread=1)
    with pytest.raises(ValueError, match=r"reads ref_joints.ref_joint_pos, ref_joints.ref_joint_vel, which"):
        resolve_leg_feedback(_cfg(), stand)


def test_bad_settings_are_refused(track_env):
    with pytest.raises(ValueError, match=r"algo.algorithm.leg_feedback_gain: -1.0; expected >= 0"):
        make_runner(track_env, _cfg(leg_feedback_gain=-1.0), log_dir=None, quiet=True)
    alg = make_runner(track_env, _cfg(), log_dir=None, quiet=True).alg
    with pytest.raises(ValueError, match=r"leg_feedback_layout: missing"):
        LegFeedbackPPO(alg.actor, alg.critic, alg.storage)


def _batch(env, lay, speed: float) -> TensorDict:
    """The env's observations, four copies, with the reference legs' speed set to ``speed`` (rad/s)
    in the first two."""
    obs = {g: torch.as_tensor(np.repeat(v, 2, axis=0), dtype=torch.float32) for g, v in env.observations().items()}
    obs["ref_joints"][:, lay["dq_ref"]] = 0.0
    obs["ref_joints"][:4, lay["dq_ref"]] = speed * lay["dq_ref_scale"]
    obs["ref_joints"][:, lay["q_ref"]] += 0.2  # an error for the legs to close
    return TensorDict(obs, batch_size=[8])


def test_only_samples_whose_reference_steps_count_and_the_loss_falls_on_a_fixed_batch(track_env):
    alg = make_runner(track_env, _cfg(leg_feedback_min_ref_speed_rad_s=0.5), log_dir=None, quiet=True).alg
    lay = resolve_leg_feedback(_cfg(), track_env)["algorithm"][LAYOUT_KEY]
    batch = _batch(track_env, lay, speed=1.0)
    assert alg.stepping(batch).tolist() == [True] * 4 + [False] * 4
    still = _batch(track_env, lay, speed=0.4)
    loss, share = alg.feedback_loss(still, torch.zeros(8, 29))
    assert share == 0.0 and loss.item() == 0.0
    mu_old = alg.actor(batch).detach()
    first, share = alg.feedback_loss(batch, mu_old)
    assert share == 0.5 and first.item() > 0
    for _ in range(30):
        loss, _ = alg.feedback_loss(batch, mu_old)
        alg.optimizer.zero_grad()
        loss.backward()
        alg.optimizer.step()
    assert loss.item() < 0.2 * first.item()
    # it moved the legs' actions towards the reference, and only the legs' are in the loss
    moved = alg.actor(batch).detach() - mu_old
    assert (moved[:4][:, LEGS] * (batch["ref_joints"][:4, lay["q_ref"]] - batch["proprio"][:4, lay["q"]])).mean() > 0


def test_an_update_runs_the_pass_after_ppo_and_logs_it(tmp_path, track_env):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    runner = make_runner(track_env, _cfg(leg_feedback_min_ref_speed_rad_s=0.0), log_dir=tmp_path, quiet=True)
    before = [p.detach().clone() for p in runner.alg.actor.parameters()]
    runner.learn(num_learning_iterations=1)
    acc = EventAccumulator(str(tmp_path), size_guidance={"scalars": 0})
    acc.Reload()
    share = [e.value for e in acc.Scalars("Loss/leg_feedback_share")]
    assert len(share) == 1 and 0 < share[0] <= 1
    assert [e.value for e in acc.Scalars("Loss/leg_feedback")][0] > 0
    assert any(not torch.equal(a, b) for a, b in zip(before, runner.alg.actor.parameters(), strict=True))
