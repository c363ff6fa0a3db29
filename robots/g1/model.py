"""Build the simulation model of the G1 with ``mujoco.MjSpec``.

The vendor MJCF carries kinematics, inertias and capsule collision geoms. This
builder adds what the project decides: physics options, floor, position actuators
with armature, gains and effort limits from :mod:`ceer_robots.motors`, the EE sites
with tool offsets, the collision set, and a ``stand`` keyframe whose feet touch the
floor.
"""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np

from ceer_robots.assets import AssetError, g1_mjcf_path
from ceer_robots.g1.definition import (
    DEFAULT_JOINT_POS,
    EE_SITES,
    JOINT_DRIVES,
    JOINT_NAMES,
    PALM_SITES,
    TOOL_OFFSETS_M,
    G1Options,
)

# Contact bits: a pair collides when (contype1 & conaffinity2) or (contype2 & conaffinity1).
BIT_FLOOR = 1
BIT_FOOT = 2
BIT_HAND = 4
BIT_OBJECT = 8
"""conaffinity bit that scene objects set to be touched by the hands (contype BIT_OBJECT)."""
BIT_BODY = 16

_FOOT_GEOM = re.compile(r"^(left|right)_foot\d+_collision$")
_HAND_GEOM = re.compile(r"^(left|right)_hand_collision$")
STAND_KEY = "stand"


def _load_vendor_spec(mjcf: Path) -> mujoco.MjSpec:
    try:
        return mujoco.MjSpec.from_file(str(mjcf))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        raise AssetError(f"{mjcf}: cannot be parsed as MJCF ({exc}); run `ceer-assets fetch --force`") from None


def _apply_collision_set(spec: mujoco.MjSpec, options: G1Options) -> None:
    col = options.collision
    for geom in spec.geoms:
        name = geom.name or ""
        if not name.endswith("_collision"):
            continue
        body_bits = BIT_BODY if col.self_collision else 0
        if _FOOT_GEOM.match(name):
            geom.contype, geom.conaffinity = body_bits, BIT_FLOOR | body_bits
            geom.condim, geom.priority = 3, 1
            geom.friction = [options.foot_friction, 0.005, 0.0001]
        elif _HAND_GEOM.match(name):
            geom.contype = BIT_HAND | body_bits
            geom.conaffinity = BIT_OBJECT | body_bits | (BIT_FLOOR if col.body_floor else 0)
            geom.condim = 3
        else:
            geom.contype = body_bits
            geom.conaffinity = body_bits | (BIT_FLOOR if col.body_floor else 0)
            geom.condim = 3 if col.body_floor else 1


def _drop_visuals(spec: mujoco.MjSpec) -> None:
    for geom in list(spec.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
            spec.delete(geom)
    for mesh in list(spec.meshes):
        spec.delete(mesh)


def _add_floor(spec: mujoco.MjSpec, options: G1Options) -> None:
    floor = spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05], rgba=[0.35, 0.4, 0.45, 1.0],
    )
    floor.contype, floor.conaffinity = BIT_FLOOR, BIT_OBJECT
    floor.friction = [options.floor_friction, 0.005, 0.0001]
    if options.visual:
        spec.worldbody.add_light(pos=[0, 0, 3.0], dir=[0, 0, -1], castshadow=False)
        spec.add_texture(name="floor_grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                         builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.3, 0.35, 0.4], rgb2=[0.4, 0.45, 0.5],
                         width=256, height=256)
        spec.add_material(name="floor_grid", textures=["", "floor_grid"], texrepeat=[8, 8], reflectance=0.1)
        floor.material = "floor_grid"
        floor.size = [20.0, 20.0, 0.05]


def _add_actuators(spec: mujoco.MjSpec) -> None:
    for name in JOINT_NAMES:
        drive = JOINT_DRIVES[name]
        joint = spec.joint(name)
        if joint is None:
            raise AssetError(f"G1 MJCF has no joint {name!r}; expected the 29-DoF G1 joint names")
        joint.armature = drive.armature_kgm2
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.actfrcrange = [-drive.effort_limit_nm, drive.effort_limit_nm]
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=drive.kp, kv=drive.kd)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-drive.effort_limit_nm, drive.effort_limit_nm]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = joint.range


def _add_ee_sites(spec: mujoco.MjSpec, options: G1Options) -> None:
    if len(options.tools) != 2:
        raise ValueError(f"G1Options.tools: expected (left, right), got {options.tools!r}")
    for (side, palm_name), tool in zip(PALM_SITES.items(), options.tools, strict=True):
        if tool not in TOOL_OFFSETS_M:
            raise ValueError(f"G1Options.tools: unknown tool {tool!r}; expected one of {sorted(TOOL_OFFSETS_M)}")
        palm = spec.site(palm_name)
        if palm is None:
            raise AssetError(f"G1 MJCF has no site {palm_name!r}")
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.asarray(palm.quat, dtype=float))
        pos = np.asarray(palm.pos) + rot.reshape(3, 3) @ np.asarray(TOOL_OFFSETS_M[tool])
        palm.parent.add_site(name=EE_SITES[side], pos=pos, quat=palm.quat, size=[0.012, 0, 0], rgba=[0, 1, 0, 1])


def default_qpos(model: mujoco.MjModel, root_height_m: float) -> np.ndarray:
    """qpos of the default pose with the pelvis at ``root_height_m``."""
    qpos = model.qpos0.copy()
    qpos[2] = root_height_m
    for name, value in DEFAULT_JOINT_POS.items():
        qpos[model.jnt_qposadr[model.joint(name).id]] = value
    return qpos


def standing_height_m(model: mujoco.MjModel) -> float:
    """Pelvis height at which the lowest foot collision point touches the floor."""
    data = mujoco.MjData(model)
    data.qpos[:] = default_qpos(model, 0.0)
    mujoco.mj_kinematics(model, data)
    lowest = np.inf
    for g in range(model.ngeom):
        if not _FOOT_GEOM.match(model.geom(g).name):
            continue
        radius, half = model.geom_size[g, 0], model.geom_size[g, 1]
        axis_z = data.geom_xmat[g].reshape(3, 3)[2, 2]
        lowest = min(lowest, data.geom_xpos[g, 2] - abs(axis_z) * half - radius)
    if not np.isfinite(lowest):
        raise AssetError("G1 model has no foot collision geoms named like 'left_foot1_collision'")
    return float(-lowest)


def build_g1_spec(options: G1Options | None = None, mjcf: Path | None = None) -> mujoco.MjSpec:
    """The G1 spec with actuators, EE sites, floor and collision set; no keyframe yet."""
    options = options or G1Options()
    spec = _load_vendor_spec(Path(mjcf) if mjcf else g1_mjcf_path())
    spec.option.timestep = options.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    if not options.visual:
        _drop_visuals(spec)
    _apply_collision_set(spec, options)
    _add_floor(spec, options)
    _add_actuators(spec)
    _add_ee_sites(spec, options)
    return spec


def compile_g1(options: G1Options | None = None, spec: mujoco.MjSpec | None = None) -> mujoco.MjModel:
    """Compile the G1 and add the ``stand`` keyframe (default pose, feet on the floor)."""
    spec = spec or build_g1_spec(options)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise AssetError(f"G1 model does not compile: {exc}") from None
    qpos = default_qpos(model, standing_height_m(model))
    ctrl = qpos[7:].copy()
    spec.add_key(name=STAND_KEY, qpos=qpos, ctrl=ctrl)
    return spec.compile()
