"""The G1 as a deployment drives it, simulated: torque-controlled motors whose driver computes the
PD law itself, and the sensors the policy's observation is built from.

* :func:`build_plant_model`: the robot's MJCF (``ceer_robots.g1``) at ``physics_hz``, its
  position servos replaced by torque motors (ctrl = torque, N m, within the effort limits), with
  the sensors a G1 has: the pelvis IMU's orientation (``framequat``), gyro and accelerometer, and each
  joint's encoder (position and velocity); optionally other contacts (``contact_timeconst_s``: every
  geom's solref time constant, the model's 0.02 s), to check a policy against a contact model it
  was not trained on.
* :class:`G1Plant`: one simulated robot. :meth:`G1Plant.step` runs one policy period: at every
  physics step the motor driver reads its encoders and applies
  ``tau = clip(kp (q* - q) - kd qdot, +-effort)``, as the G1's drivers do.
* :class:`ProprioObserver`: the ``proprio`` input from sensor readings alone, term by term as the
  contract's layout says (scale, history newest first), with its own observation and action history.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from ceer_envs import math_np
from ceer_rl.deploy.contract import StudentContract
from ceer_robots.g1 import G1Options, compile_g1
from ceer_robots.g1.definition import IMU_SITE
from ceer_robots.g1.model import STAND_KEY, build_g1_spec

IMU_QUAT = "deploy_imu_quat"
IMU_GYRO = "deploy_imu_gyro"
IMU_VEL = "deploy_imu_linvel"
"""The IMU site's linear velocity (world frame), from which the plant integrates its accelerometer."""
ENCODER_POS = "deploy_encoder_pos/"
ENCODER_VEL = "deploy_encoder_vel/"
PHYSICS_HZ = 1000
"""The deployment simulation's physics rate (training's is the contract's ``physics_hz``)."""


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the sensors' Gaussian noise (each reading, independently)."""

    imu_orientation_rad: float = 0.01
    """A random rotation (rotation vector, per axis) of the IMU's orientation."""
    gyro_rad_s: float = 0.05
    accel_m_s2: float = 0.2
    """The accelerometer's noise on its mean over a policy period."""
    encoder_rad: float = 0.002
    """The encoders' position noise in the observation (the motor driver's own loop reads them clean)."""


NO_NOISE = SensorNoise(0.0, 0.0, 0.0, 0.0)
DEFAULT_NOISE = SensorNoise()


def build_plant_model(contract: StudentContract, physics_hz: int = PHYSICS_HZ,
                      contact_timeconst_s: float | None = None) -> mujoco.MjModel:
    """The G1 with torque motors and sensors at ``physics_hz`` (see the module docstring), its
    contacts' time constant ``contact_timeconst_s`` (None: the model's)."""
    if contact_timeconst_s is not None and not contact_timeconst_s > 0.0:
        raise ValueError(f"contact time constant {contact_timeconst_s} s: expected a positive number of seconds")
    spec = build_g1_spec(G1Options(timestep_s=1.0 / physics_hz))
    actuated = {a.target: a for a in spec.actuators}
    missing = [j for j in contract.joint_names if j not in actuated]
    if missing or len(actuated) != len(contract.joint_names):
        raise ValueError(f"{contract.path}: metadata 'joint_names' do not name the G1's {len(actuated)} actuated "
                         f"joints (not in the model: {missing})")
    effort = dict(zip(contract.joint_names, contract.effort_limit_nm, strict=True))
    for joint, act in actuated.items():
        act.set_to_motor()
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [-effort[joint], effort[joint]]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-effort[joint], effort[joint]]
    site = mujoco.mjtObj.mjOBJ_SITE
    spec.add_sensor(name=IMU_QUAT, type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=site, objname=IMU_SITE)
    spec.add_sensor(name=IMU_GYRO, type=mujoco.mjtSensor.mjSENS_GYRO, objtype=site, objname=IMU_SITE)
    spec.add_sensor(name=IMU_VEL, type=mujoco.mjtSensor.mjSENS_FRAMELINVEL, objtype=site, objname=IMU_SITE)
    for j in contract.joint_names:
        spec.add_sensor(name=ENCODER_POS + j, type=mujoco.mjtSensor.mjSENS_JOINTPOS,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=j)
        spec.add_sensor(name=ENCODER_VEL + j, type=mujoco.mjtSensor.mjSENS_JOINTVEL,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=j)
    model = compile_g1(spec=spec)
    if contact_timeconst_s is not None:
        model.geom_solref[:, 0] = contact_timeconst_s
    return model


@dataclass(frozen=True)
class SensorReading:
    """What the robot measures at one instant, in the contract's joint order."""

    imu_quat: np.ndarray
    """Orientation of the pelvis (the IMU's, turned to the pelvis frame), (w, x, y, z). Shape: (4,)"""
    gyro_rad_s: np.ndarray
    """Angular velocity of the pelvis in its own frame. Shape: (3,)"""
    accel_m_s2: np.ndarray
    """The accelerometer's mean specific force (a - g) over the last policy period, in the pelvis
    frame (m/s^2; (0, 0, 9.81) upright at rest). Shape: (3,)"""
    joint_pos_rad: np.ndarray
    joint_vel_rad_s: np.ndarray


class G1Plant:
    """One simulated G1 under torque control (see the module docstring)."""

    def __init__(self, contract: StudentContract, physics_hz: int = PHYSICS_HZ,
                 model: mujoco.MjModel | None = None, contact_timeconst_s: float | None = None) -> None:
        if physics_hz % contract.policy_hz:
            raise ValueError(f"physics at {physics_hz} Hz is not a whole multiple of the policy's "
                             f"{contract.policy_hz} Hz (metadata 'policy_hz')")
        self.contract = contract
        self.model = model or build_plant_model(contract, physics_hz, contact_timeconst_s)
        self.data = mujoco.MjData(self.model)
        self.substeps = physics_hz // contract.policy_hz
        m = self.model
        self._quat, self._gyro, self._imu_vel = (
            slice(m.sensor_adr[m.sensor(n).id], m.sensor_adr[m.sensor(n).id] + m.sensor(n).dim[0])
            for n in (IMU_QUAT, IMU_GYRO, IMU_VEL))
        self.gravity_w = m.opt.gravity.copy()
        self._imu_vel_w = np.zeros(3)
        """The IMU site's velocity when the last period ended (world frame, m/s)."""
        self._imu_accel_w = np.zeros(3)
        """The IMU site's mean acceleration over the last period (world frame, m/s^2): what the
        accelerometer integrates; an impulse between periods (a kick) is in the next one."""
        self._enc_pos = np.array([m.sensor_adr[m.sensor(ENCODER_POS + j).id] for j in contract.joint_names])
        self._enc_vel = np.array([m.sensor_adr[m.sensor(ENCODER_VEL + j).id] for j in contract.joint_names])
        self._act = np.array([m.actuator(j).id for j in contract.joint_names])
        jnt = np.array([m.joint(j).id for j in contract.joint_names])
        self.joint_range_rad = m.jnt_range[jnt].copy()
        self.imu_in_pelvis = m.site_quat[m.site(IMU_SITE).id].copy()
        """The IMU's fixed orientation on the pelvis (the sensors read in its frame)."""
        self.stand_qpos = m.key(STAND_KEY).qpos.copy()
        self.joint_qpos_adr = m.jnt_qposadr[jnt]

    @property
    def physics_dt(self) -> float:
        return float(self.model.opt.timestep)

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Place the robot (generalised coordinates in the model's order) and refresh everything derived."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)
        self._imu_vel_w = self.data.sensordata[self._imu_vel].copy()
        self._imu_accel_w[:] = 0.0

    def sense(self, noise: SensorNoise = NO_NOISE, rng: np.random.Generator | None = None) -> SensorReading:
        """The sensors now (the state after the last :meth:`step` or :meth:`set_state`)."""
        s = self.data.sensordata
        quat = math_np.quat_mul(s[self._quat][None], math_np.quat_conj(self.imu_in_pelvis[None]))[0]
        gyro = math_np.quat_rotate(self.imu_in_pelvis[None], s[self._gyro][None])[0]
        q, qd = s[self._enc_pos].copy(), s[self._enc_vel].copy()
        accel = math_np.quat_rotate_inverse(quat[None], (self._imu_accel_w - self.gravity_w)[None])[0]
        if rng is not None and noise != NO_NOISE:
            tilt = math_np.rotvec_to_quat(rng.normal(0.0, noise.imu_orientation_rad, (1, 3)))
            quat = math_np.quat_mul(quat[None], tilt)[0]
            gyro = gyro + rng.normal(0.0, noise.gyro_rad_s, 3)
            accel = accel + rng.normal(0.0, noise.accel_m_s2, 3)
            q = q + rng.normal(0.0, noise.encoder_rad, q.shape)
        return SensorReading(quat, gyro, accel, q, qd)

    def joint_target(self, action: np.ndarray) -> np.ndarray:
        """The joint position targets (rad) of an action: default + scale * clip(action), within the joints' range."""
        c = self.contract
        a = np.clip(action, -c.action_clip, c.action_clip)
        return np.clip(c.default_joint_pos_rad + c.action_scale_rad * a, self.joint_range_rad[:, 0],
                       self.joint_range_rad[:, 1])

    def step(self, joint_target_rad: np.ndarray) -> None:
        """One policy period: ``substeps`` physics steps, the motor drivers' PD law at each."""
        m, d, c = self.model, self.data, self.contract
        for _ in range(self.substeps):
            mujoco.mj_step1(m, d)  # positions, velocities and sensors of the current state
            s = d.sensordata
            tau = c.kp_nm_rad * (joint_target_rad - s[self._enc_pos]) - c.kd_nms_rad * s[self._enc_vel]
            d.ctrl[self._act] = np.clip(tau, -c.effort_limit_nm, c.effort_limit_nm)
            mujoco.mj_step2(m, d)
        mujoco.mj_step1(m, d)  # the sensors and bodies of the state the period ended in
        vel = d.sensordata[self._imu_vel].copy()
        self._imu_accel_w = (vel - self._imu_vel_w) / (self.substeps * self.physics_dt)
        self._imu_vel_w = vel

    def refresh(self) -> None:
        """Recompute what is derived from the state after writing ``data.qpos`` or ``data.qvel``."""
        mujoco.mj_step1(self.model, self.data)


ProprioTerm = Callable[[SensorReading, np.ndarray, StudentContract], np.ndarray]
"""f(reading, last action, contract) -> the term's values (unscaled)."""

PROPRIO_TERMS: dict[str, ProprioTerm] = {
    "projected_gravity": lambda r, a, c: math_np.projected_gravity(r.imu_quat[None])[0],
    "root_ang_vel_b": lambda r, a, c: r.gyro_rad_s,
    "joint_pos_rel": lambda r, a, c: r.joint_pos_rad - c.default_joint_pos_rad,
    "last_action": lambda r, a, c: a,
    "imu_accel_b": lambda r, a, c: r.accel_m_s2,
}
"""Each ``proprio`` term the deployment can build, from sensors and its own action history."""


class ProprioObserver:
    """The policy's ``proprio`` input, built as the contract's layout says: each term scaled, with
    a history of its last values (newest first; a new episode fills it with the first value)."""

    def __init__(self, contract: StudentContract) -> None:
        unknown = [t["term"] for t in contract.proprio_layout if t["term"] not in PROPRIO_TERMS]
        if unknown:
            raise ValueError(f"{contract.path}: metadata 'observation_layout' has proprio term(s) {unknown} that a "
                             f"deployment cannot measure (known: {', '.join(PROPRIO_TERMS)})")
        self.contract = contract
        self.history = {t["term"]: np.zeros((t["history"], t["width"]), np.float32) for t in contract.proprio_layout}
        self.last_action = np.zeros(len(contract.joint_names), np.float32)

    def reset(self, reading: SensorReading) -> np.ndarray:
        """A new episode: no action yet; every history filled with the first value."""
        self.last_action[:] = 0.0
        return self._observe(reading, fill=True)

    def observe(self, reading: SensorReading) -> np.ndarray:
        return self._observe(reading, fill=False)

    def act(self, action: np.ndarray) -> None:
        """Record the action sent (clipped as the drivers apply it) for the next observation."""
        c = self.contract
        self.last_action[:] = np.clip(action, -c.action_clip, c.action_clip)

    def _observe(self, reading: SensorReading, fill: bool) -> np.ndarray:
        out = np.empty((1, self.contract.proprio_dim), np.float32)
        for t in self.contract.proprio_layout:
            value = np.asarray(PROPRIO_TERMS[t["term"]](reading, self.last_action, self.contract), np.float32)
            value = value.reshape(-1) * np.float32(t["scale"])
            hist = self.history[t["term"]]
            hist[1:] = hist[:-1].copy()
            hist[0] = value
            if fill:
                hist[:] = value
            out[0, t["start"]:t["stop"]] = hist.reshape(-1)
        return out
