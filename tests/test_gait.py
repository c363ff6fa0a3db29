"""The gait clock (``ceer_envs.mdp.gait``): its phase, the feet's schedule and their terms in
``CEER/G1Walk-v0``; ``ceer-eval gait``'s statistics."""


import numpy as np
import pytest

from ceer_envs import mirror as mir
from ceer_envs.mdp import gait
from ceer_envs.mdp import locomotion as loco
from ceer_envs.mdp import velocity_command as vcmd
from ceer_envs.registry import make_vec_env
from ceer_envs.tasks.walk import WalkTaskCfg
from ceer_rl.gait_report import gait_statistics

WALK = "CEER/G1Walk-v0"
CLOCK = {"observations": {"gait_clock_period_s": 0.8}, "rewards": {"gait_contact": 1.0},
         "pushes": {"speed_m_s": 0.0}}


def test_the_clock_runs_with_time():
    # period 0.8 s: a quarter period (0.2 s) is a quarter turn, 1.0 s is 1.25 periods
    t = np.array([0.0, 0.2, 0.4, 0.6, 1.0])
    np.testing.assert_allclose(gait.gait_phase(t, 0.8), [0.0, 0.25, 0.5, 0.75, 0.25], atol=1e-12)
    np.testing.assert_allclose(gait.gait_clock_features(t, 0.8),
                               [[0, 1], [1, 0], [0, -1], [-1, 0], [1, 0]], atol=1e-12)


def test_the_feet_alternate_on_the_schedule():
    # stance 60%, the right foot half a cycle behind the left: at phase 0.1 the left stands (0.1) and
    # the right just lifts (0.6 is not < 0.6); at 0.7 the left swings and the right (0.2) stands
    t = np.array([0.08, 0.24, 0.56, 0.64])  # phases 0.1, 0.3, 0.7, 0.8
    np.testing.assert_allclose(gait.foot_phases(t, 0.8), [[0.1, 0.6], [0.3, 0.8], [0.7, 0.2], [0.8, 0.3]], atol=1e-12)
    np.testing.assert_array_equal(gait.scheduled_stance(t, 0.8, 0.6),
                                  [[True, False], [True, False], [False, True], [False, True]])
    # the mirror of the clock is the clock half a period on: its features negated, the feet swapped
    t = np.linspace(0.0, 3.0, 37)
    np.testing.assert_allclose(gait.gait_clock_features(t + 0.4, 0.8), -gait.gait_clock_features(t, 0.8), atol=1e-9)
    off_edges = t + 0.013  # not on a lift-off or a touchdown, where rounding decides
    np.testing.assert_array_equal(gait.scheduled_stance(off_edges + 0.4, 0.8, 0.6),
                                  gait.scheduled_stance(off_edges, 0.8, 0.6)[:, ::-1])
    perm, sign = gait.gait_clock_mirror(2)
    np.testing.assert_array_equal(perm, [0, 1])
    np.testing.assert_array_equal(sign, [-1, -1])


def test_the_clock_in_the_walking_task():
    env = make_vec_env(WALK, num_envs=2, seed=0, nthread=1, task=CLOCK)
    obs, _ = env.reset()
    np.testing.assert_allclose(obs["gait_clock"], [[0.0, 1.0], [0.0, 1.0]], atol=1e-12)
    for _ in range(10):
        obs, *_ = env.step(np.zeros((2, 29)))
    # 10 steps of 0.02 s: phase 0.25 (unless a world fell and restarted)
    alive = env.episode_length == 10
    np.testing.assert_allclose(obs["gait_clock"][alive], np.tile([1.0, 0.0], (alive.sum(), 1)), atol=1e-9)
    # the group mirrors as its term says (symmetry augmentation)
    perm, sign = mir.group_mirror(env.cfg.observations["gait_clock"], {"gait_clock": 2}, "gait_clock")
    np.testing.assert_allclose(mir.apply(obs["gait_clock"], (perm, sign)), -obs["gait_clock"])
    # without the clock there is no group, and the walker's default has none
    assert "gait_clock" not in make_vec_env(WALK, num_envs=1, seed=0, nthread=1).obs_groups
    assert WalkTaskCfg().observations.gait_clock_period_s == 0.0
    # any task can carry it (the gate runs a clocked walker in the student's task)
    student = make_vec_env("CEER/G1EERoot-v0", num_envs=1, seed=0, nthread=1,
                           task={"observations": {"gait_clock_period_s": 0.8}})
    np.testing.assert_allclose(student.reset()[0]["gait_clock"], [[0.0, 1.0]], atol=1e-12)


def test_the_gait_rewards_pay_the_schedule_while_travelling():
    env = make_vec_env(WALK, num_envs=3, seed=0, nthread=1, task=CLOCK)
    comp, feet = env.components[vcmd.VELOCITY_COMMAND], env.components[loco.FEET]
    comp.velocity[:] = [[0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]]
    env.episode_length[:] = round(0.56 / env.step_dt)  # phase 0.7: left swinging, right standing
    feet.contact[:] = [[False, True], [True, True], [False, True]]
    period, stance = 0.8, 0.6
    # both feet as scheduled; the left foot down while it should swing; standing still: nothing paid
    np.testing.assert_allclose(gait.gait_contact_match(env, period, stance), [2.0, 1.0, 0.0])
    assert "gait_contact" in env.rewards.terms


@pytest.mark.parametrize("task, words", [
    ({"rewards": {"gait_contact": 1.0}}, "task.rewards.gait_contact: 1.0 without a gait clock"),
    ({"observations": {"gait_clock_period_s": -0.8}}, "task.observations.gait_clock_period_s: -0.8; expected 0"),
    ({"gait": {"stance_share": 0.4}}, "task.gait.stance_share: 0.4; expected a share in [0.5, 1)"),
])
def test_bad_gait_settings_are_named(task, words):
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace(")", r"\)").replace(".", r"\.")):
        make_vec_env(WALK, num_envs=1, seed=0, nthread=1, task=task)


def test_gait_statistics_of_a_hand_made_gait():
    """0.8-s cycles at 50 Hz: each foot down for 24 of 40 steps, the right half a cycle behind, so
    both are down for 2 x 4 steps of each cycle and one for the other 32: 0.8 single support, no
    flight, and one touchdown per foot per cycle."""
    dt, n = 0.02, 80
    k = np.arange(n)
    left = (k % 40) < 24
    right = ((k + 20) % 40) < 24
    contact = np.stack([left, right], axis=1)
    clearance = np.where(contact, 0.0, 0.05)
    clearance[30, 0] = 0.09  # the peak of one swing
    velocity = np.tile([0.5, 0.0, 0.1], (n, 1))
    stats = gait_statistics(contact, clearance, velocity, dt)
    assert stats["seconds"] == 1.6 and stats["vx_m_s"] == 0.5 and stats["yaw_rate_rad_s"] == 0.1
    assert stats["single_support_share"] == 0.8 and stats["flight_share"] == 0.0
    # touchdowns: the left lands at k = 40 (one), the right at 20 and 60 (two): 1.5 per foot over 1.6 s
    assert stats["touchdowns_per_s_per_foot"] == round(1.5 / 1.6, 3)
    assert stats["peak_clearance_m"] == 0.09
