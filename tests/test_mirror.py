"""Left-right mirror of observations and actions: hand-worked specs, every registered env's
groups, and a mirrored simulation whose observations are the mirrored observations."""

import numpy as np
import pytest

from ceer_envs import make_vec_env, mirror
from ceer_envs.registry import TASKS
from ceer_envs.terms import ObsTerm
from ceer_robots.g1 import JOINT_NAMES


def test_vector_and_pseudovector_mirrors():
    v = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    np.testing.assert_array_equal(mirror.apply(v, mirror.vectors(6)), [1, -2, 3, 4, -5, 6])
    np.testing.assert_array_equal(mirror.apply(v, mirror.pseudovectors(6)), [-1, 2, -3, -4, 5, -6])
    with pytest.raises(ValueError, match="multiple of 3"):
        mirror.vectors(4)


def test_point_vectors_swap_the_hands_and_keep_the_torso():
    spec = mirror.point_vectors(("left_hand", "right_hand", "torso"))
    f = np.array([1.0, 2.0, 3.0, 10.0, 20.0, 30.0, 7.0, 8.0, 9.0])
    np.testing.assert_array_equal(mirror.apply(f, spec(9)), [10, -20, 30, 1, -2, 3, 7, -8, 9])


def test_ee_root_command_mirror():
    c = np.arange(16, dtype=float)  # root x y z yaw | left x y z rx ry rz | right ...
    m = mirror.apply(c, mirror.ee_root_command(16))
    np.testing.assert_array_equal(m[:4], [0, -1, 2, -3])
    np.testing.assert_array_equal(m[4:10], [10, -11, 12, -13, 14, -15])  # the right hand, mirrored
    np.testing.assert_array_equal(m[10:], [4, -5, 6, -7, 8, -9])


def test_joint_mirror_maps_the_joint_limits_onto_each_other(g1_model):
    perm, sign = mirror.joints(len(JOINT_NAMES))
    lo = np.array([g1_model.jnt_range[g1_model.joint(j).id][0] for j in JOINT_NAMES])
    hi = np.array([g1_model.jnt_range[g1_model.joint(j).id][1] for j in JOINT_NAMES])
    # mirrored limits of the twin joint: [lo, hi] of a pitch joint, [-hi, -lo] of a roll or yaw joint
    m_lo = np.where(sign > 0, lo[perm], -hi[perm])
    m_hi = np.where(sign > 0, hi[perm], -lo[perm])
    np.testing.assert_allclose(m_lo, lo, atol=1e-3)
    np.testing.assert_allclose(m_hi, hi, atol=1e-3)
    assert JOINT_NAMES[perm[JOINT_NAMES.index("left_hip_roll_joint")]] == "right_hip_roll_joint"
    assert sign[JOINT_NAMES.index("waist_yaw_joint")] == -1 and sign[JOINT_NAMES.index("waist_pitch_joint")] == 1


@pytest.mark.parametrize("task", sorted(TASKS))
def test_every_group_of_every_env_has_an_involutive_mirror(task):
    env = make_vec_env(task, num_envs=2, seed=0, nthread=1)
    env.reset(seed=0)
    for name, group in env.obs_groups.items():
        perm, sign = group.mirror()
        assert sorted(perm) == list(range(group.dim)), name
        x = group.buffer
        np.testing.assert_array_equal(mirror.apply(mirror.apply(x, (perm, sign)), (perm, sign)), x)
    assert [env.model.actuator(i).name for i in range(env.model.nu)] == list(JOINT_NAMES)  # actions: joint order


def test_a_term_without_a_mirror_is_named():
    terms = {"gravity": ObsTerm(lambda env: None, mirror=mirror.vectors), "mystery": ObsTerm(lambda env: None)}
    with pytest.raises(ValueError, match="'mystery' has no mirror"):
        mirror.group_mirror(terms, {"gravity": 3, "mystery": 2}, "proprio")


def _mirrored_state(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    jm = mirror.joints(len(JOINT_NAMES))
    q, v = qpos.copy(), qvel.copy()
    q[1] = -q[1]  # the world's x-z plane
    q[3:7] = q[3:7] * [1.0, -1.0, 1.0, -1.0]
    q[7:] = mirror.apply(qpos[7:], jm)
    v[0:3] = qvel[0:3] * [1.0, -1.0, 1.0]  # free joint: world linear velocity
    v[3:6] = qvel[3:6] * [-1.0, 1.0, -1.0]  # and body angular velocity
    v[6:] = mirror.apply(qvel[6:], jm)
    return q, v


def test_mirrored_world_observes_the_mirrored_observations():
    """World 1 starts in the mirror image of world 0 and gets the mirrored actions: after
    the histories have filled, its observations are world 0's, mirrored."""
    env = make_vec_env("CEER/G1Stand-v0", num_envs=2, seed=0, nthread=1, obs_noise=False,
                       task={"pushes": {"speed_m_s": 0.0}, "observations": {"imu_history": 2}})
    env.reset(seed=0)
    rng = np.random.default_rng(3)
    q = env.sim.qpos[0].copy()
    q[3:7] = np.array([0.995, 0.03, -0.05, 0.08]) / np.linalg.norm([0.995, 0.03, -0.05, 0.08])
    q[7:] += rng.uniform(-0.15, 0.15, 29)
    v = rng.normal(0.0, 0.2, env.sim.qvel.shape[1])
    env.sim.qpos[0], env.sim.qvel[0] = q, v
    env.sim.qpos[1], env.sim.qvel[1] = _mirrored_state(q, v)
    env.sim.refresh(np.array([0, 1]))
    act_m = mirror.action_mirror()
    for _ in range(4):  # joint positions are kept for 3 steps, actions and the accelerometer for 2
        a0 = rng.uniform(-0.3, 0.3, 29).astype(np.float32)
        env.step(np.stack([a0, mirror.apply(a0, act_m)]))
    assert not (env.terminated | env.truncated).any()
    for name, group in env.obs_groups.items():
        x = group.buffer
        np.testing.assert_allclose(x[1], mirror.apply(x[0], group.mirror()), atol=2e-3, err_msg=name)


def test_a_mirrored_clip_is_what_the_mirrored_joints_give():
    """Forward kinematics of the mirrored root and joints reproduces the mirrored bodies."""
    from ceer_envs.motion import G1Kinematics
    from ceer_envs.motion.mirror import mirror_clip
    from ceer_envs.motion.procedural import ProceduralGenerator

    kin = G1Kinematics.shared()
    clip = ProceduralGenerator(kin).generate(2.0, seed=5)  # reaches with one hand: not symmetric
    m = mirror_clip(clip)
    assert m.name.endswith("_mirrored") and not np.allclose(m.joint_pos, clip.joint_pos)
    fk = kin.forward(m.root_pos_w, m.root_quat_w, m.joint_pos)
    np.testing.assert_allclose(fk["body_pos_w"], m.body_pos_w, atol=2e-5)
    dots = np.abs(np.sum(fk["body_quat_w"] * m.body_quat_w, axis=-1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-5)
    back = mirror_clip(m)
    np.testing.assert_allclose(back.body_pos_w, clip.body_pos_w, atol=1e-12)
    np.testing.assert_allclose(back.joint_pos, clip.joint_pos, atol=1e-12)


def test_tracking_observations_of_a_mirrored_world_on_the_mirrored_clip(tmp_path):
    """CEER/G1Track-v0: world 1 plays the mirrored clip from the mirrored state with the
    mirrored actions; every group (ref_joints, privileged, command_ee too) is world 0's, mirrored."""
    from ceer_envs.motion import G1Kinematics
    from ceer_envs.motion.clip import save_motion
    from ceer_envs.motion.mirror import mirror_clip
    from ceer_envs.motion.procedural import ProceduralGenerator

    clip = ProceduralGenerator(G1Kinematics.shared()).generate(3.0, seed=5)
    paths = [save_motion(clip, tmp_path / "a.npz"), save_motion(mirror_clip(clip), tmp_path / "b.npz")]
    env = make_vec_env("CEER/G1Track-v0", num_envs=2, seed=0, nthread=1, obs_noise=False,
                       task={"motion": {"motions": [str(p) for p in paths], "split": None, "extra_motions": []},
                             "forces": {"enabled": False}, "randomization": {"enabled": False},
                             "pushes": {"speed_m_s": 0.0}})
    env.reset(seed=0)
    m = env.components["motion"]
    m.clip_ids[:] = [0, 1]
    m.times_s[:] = 1.2
    q, v = m.reference_state(np.array([0]))
    env.sim.qpos[0], env.sim.qvel[0] = q[0], v[0]
    env.sim.qpos[1], env.sim.qvel[1] = _mirrored_state(q[0], v[0])
    env.sim.refresh(np.array([0, 1]))
    m.reset(env, np.array([0, 1]))
    rng = np.random.default_rng(4)
    act_m = mirror.action_mirror()
    for _ in range(4):
        a0 = rng.uniform(-0.3, 0.3, 29).astype(np.float32)
        env.step(np.stack([a0, mirror.apply(a0, act_m)]))
    assert not (env.terminated | env.truncated).any() and m.clip_ids.tolist() == [0, 1]
    for name, group in env.obs_groups.items():
        x = group.buffer
        # the torso's spring point is the IMU site, 2.2 mm right of the sagittal plane
        np.testing.assert_allclose(x[1], mirror.apply(x[0], group.mirror()), atol=5e-3, err_msg=name)


def test_the_library_can_hold_the_mirrored_clips_too(tmp_path):
    from ceer_envs.motion import G1Kinematics
    from ceer_envs.motion.clip import save_motion
    from ceer_envs.motion.procedural import ProceduralGenerator

    clip = ProceduralGenerator(G1Kinematics.shared()).generate(1.0, seed=2)
    clip.name = "reach"
    (tmp_path / "proc").mkdir()
    path = save_motion(clip, tmp_path / "proc" / "reach.npz")
    env = make_vec_env("CEER/G1Track-v0", num_envs=2, seed=0, nthread=1,
                       task={"motion": {"motions": [str(path)], "split": None, "extra_motions": [], "mirrored": True}})
    lib = env.components["motion"].library
    assert lib.names == ["reach", "reach_mirrored"] and lib.groups == ["proc", "proc"]
    np.testing.assert_allclose(lib.arrays["joint_pos"][lib.starts[1]:],
                               mirror.apply(lib.arrays["joint_pos"][:lib.starts[1]], mirror.joints(29)), atol=1e-6)
