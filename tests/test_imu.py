"""The pelvis accelerometer (``task.observations.imu_history``): in the env and in the deployment
plant it reads gravity alone at rest, nothing in free fall, and a kick as its velocity change over
the step, in the pelvis frame; its site velocity is MuJoCo's."""

import mujoco
import numpy as np
import pytest

from ceer_envs import make_vec_env
from ceer_envs.mdp.imu import ACCELEROMETER, site_lin_vel_w
from ceer_envs.tasks.common import ObservationsCfg
from ceer_robots.g1 import IMU_SITE

G = 9.81
YAW_90 = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
"""The pelvis turned 90 degrees left: world x is the pelvis's -y."""


def _stand_env(imu_history=1, num_envs=1):
    return make_vec_env("CEER/G1Stand-v0", num_envs=num_envs, seed=0, nthread=1, obs_noise=False,
                        task={"pushes": {"speed_m_s": 0.0}, "observations": {"imu_history": imu_history}})


def _imu(env) -> np.ndarray:
    """The accelerometer's newest reading in ``proprio`` (g)."""
    t = next(t for t in env.observation_layout()["proprio"] if t["term"] == "imu_accel_b")
    return env.observations()["proprio"][:, t["start"]:t["start"] + 3]


def _place(env, height_m: float, quat=(1.0, 0.0, 0.0, 0.0)) -> None:
    """Every world reset into the default pose at rest, its pelvis at ``height_m``."""
    q = env.stand_qpos.copy()
    q[2], q[3:7] = height_m, quat
    env.reset_to(np.tile(q, (env.num_envs, 1)), np.zeros((env.num_envs, env.model.nv)))


def test_after_a_reset_the_accelerometer_reads_gravity_alone():
    """No motion yet: the reading is minus the projected gravity, 1 g up when upright."""
    env = _stand_env(num_envs=3)
    env.reset(seed=1)
    proprio = env.observations()["proprio"]
    np.testing.assert_allclose(_imu(env), -proprio[:, 0:3], atol=1e-6)
    _place(env, 2.0)
    np.testing.assert_allclose(_imu(env)[0], [0.0, 0.0, 1.0], atol=1e-6)


@pytest.mark.parametrize("quat, kick_reading", [((1.0, 0.0, 0.0, 0.0), [2.5484, 0.0, 0.0]),
                                                (tuple(YAW_90), [0.0, -2.5484, 0.0])])
def test_in_free_fall_the_accelerometer_reads_zero_and_a_kick_its_velocity_change(quat, kick_reading):
    """2 m up in the default pose, the targets at the pose: one step of free fall reads 0; a
    0.5 m/s kick along world x then reads 0.5 / 0.02 s = 25 m/s^2 = 2.548 g along the pelvis's
    own axis for world x (x upright facing x, -y turned 90 degrees left)."""
    env = _stand_env()
    _place(env, 2.0, quat)
    env.step_inplace(np.zeros((1, 29), np.float32))
    np.testing.assert_allclose(_imu(env)[0], 0.0, atol=1e-4)
    env.sim.qvel[0, 0] += 0.5  # as events.push_root kicks, between two steps
    env.sim.refresh(np.array([0]))
    env.step_inplace(np.zeros((1, 29), np.float32))
    np.testing.assert_allclose(_imu(env)[0], kick_reading, atol=1e-3)


def test_the_imu_site_velocity_is_mujocos():
    """The pelvis velocity plus the lever arm equals mj_objectVelocity of the IMU site."""
    env = _stand_env()
    rng = np.random.default_rng(0)
    q = env.stand_qpos.copy()
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    v = rng.normal(0.0, 1.0, env.model.nv)
    env.sim.set_state(np.array([0]), q[None], v[None], q[None, 7:])
    data = mujoco.MjData(env.model)
    data.qpos[:], data.qvel[:] = q, v
    mujoco.mj_forward(env.model, data)
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(env.model, data, mujoco.mjtObj.mjOBJ_SITE, env.model.site(IMU_SITE).id, vel, 0)
    offset = env.components[ACCELEROMETER].offset_b
    np.testing.assert_allclose(site_lin_vel_w(env, offset)[0], vel[3:], atol=1e-9)
    assert np.linalg.norm(offset) > 0.05  # the lever arm is there to test


def test_without_imu_history_proprio_has_no_accelerometer_and_a_negative_one_is_refused():
    env = _stand_env(imu_history=0)
    assert "imu_accel_b" not in {t["term"] for t in env.observation_layout()["proprio"]}
    assert ACCELEROMETER not in env.components
    with pytest.raises(ValueError, match=r"task.observations.imu_history: -1"):
        ObservationsCfg(imu_history=-1)


def test_the_deploy_plants_accelerometer_reads_gravity_free_fall_and_a_kick():
    """The plant (torque motors at 1 kHz) integrates its accelerometer over the policy period: at
    rest 9.81 m/s^2 up, 0 in free fall, a kick between periods as 0.5 m/s / 20 ms; its observer
    puts the reading, scaled to g, where the contract's layout says."""
    from ceer_rl.deploy.contract import StudentContract
    from ceer_rl.deploy.robot import NO_NOISE, G1Plant, ProprioObserver
    from ceer_rl.export import deployment_metadata

    env = make_vec_env("CEER/G1EERoot-v0", num_envs=1, seed=0, nthread=1, obs_noise=False,
                       task={"observations": {"imu_history": 2}, "randomization": {"enabled": False}})
    contract = StudentContract.from_metadata(deployment_metadata(env), "<env>")
    plant, observer = G1Plant(contract), ProprioObserver(contract)
    q = plant.stand_qpos.copy()
    q[2], q[3:7] = 2.0, YAW_90
    plant.set_state(q, np.zeros(plant.model.nv))
    np.testing.assert_allclose(plant.sense(NO_NOISE).accel_m_s2, [0.0, 0.0, G], atol=1e-9)
    target = plant.joint_target(np.zeros(29))
    plant.step(target)
    np.testing.assert_allclose(plant.sense(NO_NOISE).accel_m_s2, 0.0, atol=1e-3)
    observer.reset(plant.sense(NO_NOISE))
    plant.data.qvel[0] += 0.5
    plant.refresh()
    plant.step(target)
    reading = plant.sense(NO_NOISE)
    np.testing.assert_allclose(reading.accel_m_s2, [0.0, -25.0, 0.0], atol=1e-2)
    t = next(t for t in contract.proprio_layout if t["term"] == "imu_accel_b")
    obs = observer.observe(reading)[0, t["start"]:t["stop"]]
    np.testing.assert_allclose(obs, [0.0, -25.0 / G, 0.0, 0.0, 0.0, 0.0], atol=1e-3)  # newest first
