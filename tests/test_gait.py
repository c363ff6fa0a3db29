"""The gait clock (``ceer_envs.mdp.gait``): its phase, the feet's schedule, the swing pattern and
their terms in ``CEER/G1Walk-v0``."""

import math

import mujoco
import numpy as np
import pytest

from ceer_envs import mirror as mir
from ceer_envs.mdp import gait
from ceer_envs.mdp import locomotion as loco
from ceer_envs.mdp import velocity_command as vcmd
from ceer_envs.registry import make_vec_env
from ceer_envs.tasks.walk import WalkTaskCfg
from ceer_rl.gait_report import gait_statistics
from ceer_robots.g1 import JOINT_NAMES

WALK = "CEER/G1Walk-v0"
CLOCK = {"observations": {"gait_clock_period_s": 0.8}, "rewards": {"gait_contact": 1.0, "gait_leg_pattern": 1.0},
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
    # swing progress (phase - 0.6) / 0.4: right 0 at 0.6, 0.5 at 0.8 (the peak); left 0.25 at 0.7, 0.5 at 0.8
    np.testing.assert_allclose(gait.swing_lift(t, 0.8, 0.6),
                               [[0, 0], [0, 1], [math.sin(math.pi / 4), 0], [1, 0]], atol=1e-12)
    # the mirror of the clock is the clock half a period on: its features negated, the feet swapped
    t = np.linspace(0.0, 3.0, 37)
    np.testing.assert_allclose(gait.gait_clock_features(t + 0.4, 0.8), -gait.gait_clock_features(t, 0.8), atol=1e-9)
    np.testing.assert_allclose(gait.swing_lift(t + 0.4, 0.8, 0.6), gait.swing_lift(t, 0.8, 0.6)[:, ::-1], atol=1e-9)
    perm, sign = gait.gait_clock_mirror(2)
    np.testing.assert_array_equal(perm, [0, 1])
    np.testing.assert_array_equal(sign, [-1, -1])


def test_the_swing_pattern_lifts_a_flat_foot():
    """The pattern's peak offsets at the shipped amplitude, on the standing pose with the pelvis held:
    the swinging foot rises about 9 cm (the swing-height term asks for 8) with its sole level, the
    other foot does not move."""
    env = make_vec_env(WALK, num_envs=1, seed=0, nthread=1, task=CLOCK)
    env.episode_length[:] = round(0.64 / env.step_dt)  # phase 0.8: the left foot at its swing's peak
    target = gait.leg_pattern_targets(env, 0.8, gait.GaitCfg())
    leg = [JOINT_NAMES.index(n) for n in gait.LEG_JOINTS]
    offsets = target[0] - env.default_joint_pos[leg]
    left = [gait.LEG_JOINTS.index(n) for n in gait.LEG_SWING_JOINTS[0]]
    np.testing.assert_allclose(offsets[left], [-0.3, 0.6, -0.3], atol=1e-12)
    assert np.count_nonzero(offsets) == 3
    data = mujoco.MjData(env.model)
    data.qpos[:] = env.stand_qpos
    mujoco.mj_kinematics(env.model, data)
    before = {b: data.body(b).xpos.copy() for b in ("left_ankle_roll_link", "right_ankle_roll_link")}
    data.qpos[7 + np.array(leg)] = target[0]
    mujoco.mj_kinematics(env.model, data)
    lift = data.body("left_ankle_roll_link").xpos[2] - before["left_ankle_roll_link"][2]
    assert 0.08 < lift < 0.10
    assert data.body("left_ankle_roll_link").xmat.reshape(3, 3)[2, 2] > 0.9999  # the sole level
    np.testing.assert_allclose(data.body("right_ankle_roll_link").xpos, before["right_ankle_roll_link"], atol=1e-12)


def test_the_stride_sweeps_each_stance_foot_from_front_to_back():
    # stance 60% of 0.8 s: the left foot's sweep runs -1 -> +1 over phases 0-0.6 (0 at 0.3), then
    # back as cos(pi s) over its swing (0 halfway, at 0.8); the right foot is half a cycle behind
    # (phases 0.5, 0.8, 0.1, 0.3)
    t = np.array([0.0, 0.24, 0.48, 0.64])  # phases 0, 0.3, 0.6, 0.8
    np.testing.assert_allclose(gait.stride_sweep(t, 0.8, 0.6),
                               [[-1, 2 / 3], [0, 0], [1, -2 / 3], [0, 0]], atol=1e-12)
    # 1 m/s forward, 0.2 m/s left, 0.5 rad/s: the foot stands 0.48 s, so the pelvis passes 0.48 m over
    # it (asin(0.24 / 0.6) either side of a 0.6 m leg), 0.096 m sideways and turns 0.24 rad; a stride
    # longer than the leg swings it a quarter turn
    amp = gait.stride_amplitudes_rad(np.array([[1.0, 0.2, 0.5], [-4.0, 0.0, 0.0]]), 0.48, 0.6)
    np.testing.assert_allclose(amp, [[math.asin(0.4), math.asin(0.08), 0.12], [-math.pi / 2, 0, 0]], atol=1e-12)
    per_rad = gait.stride_offsets_per_rad()
    left_hip_pitch, left_ankle_pitch = (JOINT_NAMES.index(f"left_{j}_joint") for j in ("hip_pitch", "ankle_pitch"))
    assert per_rad[0, 0, left_hip_pitch] == 1.0 and per_rad[0, 0, left_ankle_pitch] == -1.0
    assert per_rad[2, 1, JOINT_NAMES.index("right_hip_yaw_joint")] == -1.0 and np.count_nonzero(per_rad) == 10
    off = gait.stride_offsets_rad(np.zeros(1), np.array([[1.0, 0.2, 0.5]]), 0.8, gait.GaitCfg(stride_leg_length_m=0.6))
    assert off[0, left_hip_pitch] == pytest.approx(-math.asin(0.4))  # the left foot lands in front
    assert np.count_nonzero(gait.stride_offsets_rad(np.zeros(1), np.ones((1, 3)), 0.8, gait.GaitCfg())) == 0


def test_the_stride_carries_the_foot_as_far_as_the_pelvis_travels():
    """On the G1's kinematics (pelvis held), from the start of a stance to its end the left ankle
    moves back under the pelvis by v T (to 5%: a knee-bent leg is not the rigid 0.6 m one of the
    formula; sideways to 15%: the hip roll axis is 0.52 m above the ankle), turns by w T (to 15%:
    the hip yaw axis leans with the bent leg, about 28 degrees at the default pose) and keeps its
    sole level."""
    cfg = gait.GaitCfg(stride_leg_length_m=0.6)
    env = make_vec_env(WALK, num_envs=1, seed=0, nthread=1, task=CLOCK)
    leg = [JOINT_NAMES.index(n) for n in gait.LEG_JOINTS]
    data = mujoco.MjData(env.model)

    def left_foot(t: float, velocity: list[float]) -> tuple[np.ndarray, float, float]:
        data.qpos[:] = env.stand_qpos
        offsets = gait.stride_offsets_rad(np.array([t]), np.array([velocity]), 0.8, cfg)[0]
        data.qpos[7 + np.array(leg)] += offsets[leg]
        mujoco.mj_kinematics(env.model, data)
        rot = data.body("left_ankle_roll_link").xmat.reshape(3, 3)
        return data.body("left_ankle_roll_link").xpos.copy(), math.atan2(rot[1, 0], rot[0, 0]), rot[2, 2]

    for velocity, axis, travel, rel in (([1.0, 0.0, 0.0], 0, 0.48, 0.05), ([-1.5, 0.0, 0.0], 0, -0.72, 0.05),
                                        ([0.0, 0.3, 0.0], 1, 0.144, 0.15)):
        start, _, level0 = left_foot(0.0, velocity)
        end, _, level1 = left_foot(0.48 - 1e-9, velocity)
        assert start[axis] - end[axis] == pytest.approx(travel, rel=rel)
        assert min(level0, level1) > 0.999
    (_, yaw0, _), (_, yaw1, _) = left_foot(0.0, [0.0, 0.0, 1.0]), left_foot(0.48 - 1e-9, [0.0, 0.0, 1.0])
    assert yaw0 - yaw1 == pytest.approx(0.48, rel=0.15)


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
    # the legs at the pattern's targets pay 1; at the default pose the left leg is off by the pattern's
    # offsets at a quarter through its swing: 0.3 sin(pi/4) (-1, 2, -1)
    cfg = gait.GaitCfg()
    leg = np.array([JOINT_NAMES.index(n) for n in gait.LEG_JOINTS])
    env.sim.qpos[:, 7 + leg] = gait.leg_pattern_targets(env, period, cfg)
    env.sim.qpos[1:, 7:] = env.default_joint_pos
    env.sim.refresh(np.arange(3))
    off = 0.3 * math.sin(math.pi / 4)
    np.testing.assert_allclose(gait.gait_leg_pattern_exp(env, period, cfg, sigma_rad=0.5),
                               [1.0, math.exp(-6 * off**2 / 0.25), 0.0], atol=1e-9)
    assert {"gait_contact", "gait_leg_pattern"} <= set(env.rewards.terms)
    # with a stride the targets carry the commanded 0.5 m/s too: the right foot, a third through its
    # stance (phase 0.2), is at -1/3 of its sweep, asin(0.5 * 0.24 / 0.6) either side of the hip
    strided = gait.GaitCfg(stride_leg_length_m=0.6)
    moved = gait.leg_pattern_targets(env, period, strided) - gait.leg_pattern_targets(env, period, cfg)
    hip, ankle = (gait.LEG_JOINTS.index(f"right_{j}_joint") for j in ("hip_pitch", "ankle_pitch"))
    assert moved[0, hip] == pytest.approx(-math.asin(0.2) / 3) and moved[0, ankle] == pytest.approx(math.asin(0.2) / 3)
    np.testing.assert_allclose(moved[2], 0.0)  # standing still: no stride


@pytest.mark.parametrize("task, words", [
    ({"rewards": {"gait_contact": 1.0}}, "task.rewards.gait_contact: 1.0 without a gait clock"),
    ({"observations": {"gait_clock_period_s": -0.8}}, "task.observations.gait_clock_period_s: -0.8; expected 0"),
    ({"gait": {"stance_share": 0.4}}, "task.gait.stance_share: 0.4; expected a share in [0.5, 1)"),
    ({"gait": {"swing_amplitude_rad": -0.1}}, "task.gait.swing_amplitude_rad: -0.1"),
    ({"gait": {"stride_leg_length_m": -0.6}}, "task.gait.stride_leg_length_m: -0.6; expected a length >= 0"),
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
