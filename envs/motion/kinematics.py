"""Forward kinematics of the project's G1 for motion clips, and finite-difference velocities."""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from ceer_envs import math_np
from ceer_envs.motion.clip import MotionClip
from ceer_robots.g1 import JOINT_NAMES, compile_g1


def linear_velocity(x: np.ndarray, dt: float) -> np.ndarray:
    """d/dt of positions along axis 0: central differences, one-sided at the ends."""
    return np.gradient(x, dt, axis=0)


def angular_velocity_w(q: np.ndarray, dt: float) -> np.ndarray:
    """World-frame angular velocity (rad/s) of quaternion trajectories, along axis 0.

    Central: w_t = rotvec(q_{t+1} q_{t-1}^-1) / (2 dt); one-sided at the ends.
    """
    out = np.empty(q.shape[:-1] + (3,))
    if q.shape[0] < 2:
        out[:] = 0.0
        return out
    out[1:-1] = math_np.quat_to_rotvec(math_np.quat_mul(q[2:], math_np.quat_conj(q[:-2]))) / (2.0 * dt)
    out[0] = math_np.quat_to_rotvec(math_np.quat_mul(q[1], math_np.quat_conj(q[0]))) / dt
    out[-1] = math_np.quat_to_rotvec(math_np.quat_mul(q[-1], math_np.quat_conj(q[-2]))) / dt
    return out


class G1Kinematics:
    """Body and site poses of the G1 from root pose and joint positions."""

    def __init__(self, model: mujoco.MjModel | None = None) -> None:
        self.model = model if model is not None else compile_g1()
        self.data = mujoco.MjData(self.model)
        self.body_names: tuple[str, ...] = tuple(self.model.body(i).name for i in range(1, self.model.nbody))
        """Bodies in MuJoCo depth-first order, world excluded; index 0 is the pelvis."""
        names = tuple(self.model.joint(i).name for i in range(1, self.model.njnt))
        if names != JOINT_NAMES:
            raise ValueError(f"model joints {names} differ from JOINT_NAMES")

    @staticmethod
    @functools.cache
    def shared() -> G1Kinematics:
        """One instance per process, on the default training model."""
        return G1Kinematics()

    def forward(self, root_pos_w: np.ndarray, root_quat_w: np.ndarray, joint_pos: np.ndarray,
                sites: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
        """Per frame: ``body_pos_w`` (T, B, 3), ``body_quat_w`` (T, B, 4) and, for each
        site named, ``site_pos_w[name]`` (T, 3) and ``site_quat_w[name]`` (T, 4)."""
        m, d = self.model, self.data
        t = joint_pos.shape[0]
        body_pos = np.empty((t, m.nbody - 1, 3))
        body_quat = np.empty((t, m.nbody - 1, 4))
        site_ids = [m.site(s).id for s in sites]
        site_pos = np.empty((t, len(sites), 3))
        site_mat = np.empty((t, len(sites), 9))
        quat = math_np.normalize(np.asarray(root_quat_w, dtype=float))
        for i in range(t):
            d.qpos[0:3] = root_pos_w[i]
            d.qpos[3:7] = quat[i]
            d.qpos[7:] = joint_pos[i]
            mujoco.mj_kinematics(m, d)
            body_pos[i] = d.xpos[1:]
            body_quat[i] = d.xquat[1:]
            if site_ids:
                site_pos[i] = d.site_xpos[site_ids]
                site_mat[i] = d.site_xmat[site_ids]
        out = {"body_pos_w": body_pos, "body_quat_w": body_quat, "site_pos_w": {}, "site_quat_w": {}}
        for k, name in enumerate(sites):
            out["site_pos_w"][name] = site_pos[:, k]
            out["site_quat_w"][name] = math_np.quat_from_matrix(site_mat[:, k].reshape(t, 3, 3))
        return out

    def foot_geoms(self) -> dict[str, list[int]]:
        """Collision capsules of each foot, by side."""
        out: dict[str, list[int]] = {"left": [], "right": []}
        for g in range(self.model.ngeom):
            name = self.model.geom(g).name
            for side in out:
                if name.startswith(f"{side}_foot") and name.endswith("_collision"):
                    out[side].append(g)
        return out

    def lowest_foot_point(self, clip: MotionClip) -> dict[str, np.ndarray]:
        """Height (m) of the lowest point of each foot's collision capsules, per frame. Shape: (T,)"""
        return self.com_and_feet(clip)[2]

    def com_and_feet(self, clip: MotionClip) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
        """Per frame, for balance: the whole robot's centre of mass ``com_w`` (T, 3); per foot
        the world xy of both ends of each collision capsule's axis ``ends[side]`` (T, 2K, 2);
        and the height (m) of the foot's lowest point ``lowest[side]`` (T,)."""
        m, d = self.model, self.data
        clip = clip.in_joint_order()
        feet = self.foot_geoms()
        t = clip.num_frames
        com = np.empty((t, 3))
        ends = {side: np.empty((t, 2 * len(ids), 2)) for side, ids in feet.items()}
        lowest = {side: np.empty(t) for side in feet}
        quat = math_np.normalize(clip.root_quat_w)
        for i in range(t):
            d.qpos[0:3] = clip.root_pos_w[i]
            d.qpos[3:7] = quat[i]
            d.qpos[7:] = clip.joint_pos[i]
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            com[i] = d.subtree_com[1]
            for side, ids in feet.items():
                axis = d.geom_xmat[ids].reshape(-1, 3, 3)[:, :, 2]  # capsule axis: the geom's z
                half = m.geom_size[ids, 1:2] * axis
                ends[side][i] = np.concatenate((d.geom_xpos[ids] - half, d.geom_xpos[ids] + half))[:, :2]
                lowest[side][i] = np.min(d.geom_xpos[ids, 2] - np.abs(axis[:, 2]) * m.geom_size[ids, 1]
                                         - m.geom_size[ids, 0])
        return com, ends, lowest

    def foot_support_center_b(self) -> np.ndarray:
        """Centre (x, y in m, ankle-roll body frame) of the box around one foot's collision
        capsules, on the foot's midline (y = 0; the capsules are symmetric about it to 0.3 mm):
        the point the generator puts the ZMP on when that foot carries the robot."""
        ids = self.foot_geoms()["left"]
        m = self.model
        axis = np.array([math_np.quat_rotate(q, np.array([0.0, 0.0, 1.0])) for q in m.geom_quat[ids]])
        half = m.geom_size[ids, 1:2] * axis
        pts = np.concatenate((m.geom_pos[ids] - half, m.geom_pos[ids] + half))[:, :2]
        return 0.5 * (pts.min(axis=0) + pts.max(axis=0)) * np.array([1.0, 0.0])

    def clip_from_root_and_joints(self, fps: float, root_pos_w: np.ndarray, root_quat_w: np.ndarray,
                                  joint_pos: np.ndarray, name: str = "") -> MotionClip:
        """A full clip (bodies and velocities) from root trajectory and joint positions (JOINT_NAMES order)."""
        dt = 1.0 / fps
        fk = self.forward(root_pos_w, root_quat_w, joint_pos)
        return MotionClip(
            fps=float(fps),
            joint_pos=np.asarray(joint_pos, dtype=float),
            joint_vel=linear_velocity(np.asarray(joint_pos, dtype=float), dt),
            body_pos_w=fk["body_pos_w"],
            body_quat_w=fk["body_quat_w"],
            body_lin_vel_w=linear_velocity(fk["body_pos_w"], dt),
            body_ang_vel_w=angular_velocity_w(fk["body_quat_w"], dt),
            joint_names=JOINT_NAMES,
            body_names=self.body_names,
            name=name,
        )

    def resample(self, clip: MotionClip, fps: float = 50.0) -> MotionClip:
        """The clip at ``fps``: joints and root position lerped, root orientation slerped,
        bodies recomputed with this model, velocities by finite differences."""
        clip = clip.in_joint_order()
        if abs(clip.fps - fps) < 1e-9 and clip.body_names == self.body_names:
            return clip
        n_out = int(np.floor(clip.duration_s * fps + 1e-9)) + 1
        f = np.arange(n_out) / fps * clip.fps
        i0 = np.minimum(np.floor(f).astype(int), clip.num_frames - 1)
        i1 = np.minimum(i0 + 1, clip.num_frames - 1)
        a = (f - i0)[:, None]
        joint_pos = (1 - a) * clip.joint_pos[i0] + a * clip.joint_pos[i1]
        root_pos = (1 - a) * clip.root_pos_w[i0] + a * clip.root_pos_w[i1]
        root_quat = math_np.quat_slerp(clip.root_quat_w[i0], clip.root_quat_w[i1], a[:, 0])
        return self.clip_from_root_and_joints(fps, root_pos, root_quat, joint_pos, name=clip.name)
