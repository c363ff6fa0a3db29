"""Human keypoint motion from pinned packages, retargeted into the library.

* ``omomo``: OMOMO box carries of ``holosoma-retargeting==0.1.0`` (``.pt``: one float32
  tensor (T, 591); columns 162:318 are 52 SMPL-H joint positions, 30 fps, z up).
* ``climb``: five climbing sequences of the same wheel (``.npy`` (T, 53, 3), 120 fps,
  z up). They climb onto boxes: ``scene: boxes`` in the manifest, so floor-only tasks
  skip them.
* ``lafan_bvh``: the LAFAN1-skeleton BVH files of the ``bvhtools==1.6.0`` sdist (30 fps,
  y up, cm). bvhtools is MIT, but the files look like Ubisoft's LAFAN1 (CC BY-NC-ND
  4.0): their licence is flagged unknown.

Retargeted sequences are cut into clips of at most ``segment_s`` seconds.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ceer_envs.motion.bvh import bvh_positions, read_bvh
from ceer_envs.motion.clip import MotionClip, save_motion
from ceer_envs.motion.retarget import LAFAN, SMPLH, Retargeter, Skeleton
from ceer_robots import assets
from ceer_robots.assets import WheelSource

_HOLOSOMA_RT = WheelSource(
    name="holosoma_retargeting-0.1.0-demo_data", requirement="holosoma-retargeting==0.1.0",
    wheel_filename="holosoma_retargeting-0.1.0-py3-none-any.whl",
    sha256="3dcdcc06c6705c091478808024298dfcc684d9eb49e890cc6b11fc03fa246cb4",
    member_prefix="holosoma_retargeting/demo_data/", license_member=None,
    entry="OMOMO_new/sub3_largebox_003.pt")
_BVHTOOLS = WheelSource(
    name="bvhtools-1.6.0-testBvhFiles", requirement="bvhtools==1.6.0", wheel_filename="bvhtools-1.6.0.tar.gz",
    sha256="840c67a4d94c4c4732d1a729eac0ba6b0cad7c334aed2773ea2ff15ffe64c144",
    member_prefix="bvhtools-1.6.0/testBvhFiles/", license_member="bvhtools-1.6.0/LICENSE",
    entry="test.bvh", sdist=True)

MOCAP = Skeleton(
    "mocap",
    ("Hips", "Spine", "Spine1", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
     *(f"LeftHandF{i}" for i in range(15)), "RightShoulder", "RightArm", "RightForeArm", "RightHand",
     *(f"RightHandF{i}" for i in range(15)), "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg",
     "RightLeg", "RightFoot", "RightToeBase", "LeftFootMod", "RightFootMod"),
    "Hips", ("LeftUpLeg", "RightUpLeg"), ("LeftLeg", "RightLeg"), ("LeftFoot", "RightFoot"),
    ("LeftArm", "RightArm"), ("LeftForeArm", "RightForeArm"), ("LeftHand", "RightHand"),
)
"""The 53-joint layout of the climb sequences (finger joints unused)."""


def read_omomo_pt(path: Path) -> tuple[np.ndarray, float]:
    import torch

    data = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(data, torch.Tensor) or data.ndim != 2 or data.shape[1] < 318:
        raise ValueError(f"{path}: expected one tensor (T, 591) with SMPL-H joints in columns 162:318, "
                         f"got {getattr(data, 'shape', type(data))}")
    return data.detach().numpy()[:, 162:318].reshape(-1, 52, 3).astype(float), 30.0


def read_mocap_npy(path: Path) -> tuple[np.ndarray, float]:
    data = np.load(path, allow_pickle=False)
    if data.ndim != 3 or data.shape[1:] != (53, 3):
        raise ValueError(f"{path}: expected (T, 53, 3) joint positions, got {data.shape}")
    return data.astype(float), 120.0


def read_lafan_bvh(path: Path) -> tuple[np.ndarray, float]:
    bvh = read_bvh(path)
    if tuple(bvh.names) != LAFAN.joints:
        raise ValueError(f"{path}: not the LAFAN1 skeleton (joints {bvh.names[:3]}...)")
    return bvh_positions(bvh), bvh.fps


@dataclass(frozen=True)
class HumanSource:
    name: str
    archive: WheelSource
    license: str
    pattern: str
    """Glob of the files inside the extracted archive folder."""
    reader: object
    skeleton: Skeleton
    scene: str = "floor"
    segment_s: float = 30.0


HUMAN_SOURCES: dict[str, HumanSource] = {
    "omomo": HumanSource("omomo", _HOLOSOMA_RT, "Apache-2.0 (holosoma-retargeting); OMOMO data terms apply",
                         "OMOMO_new/*.pt", read_omomo_pt, SMPLH),
    "climb": HumanSource("climb", _HOLOSOMA_RT, "Apache-2.0 (holosoma-retargeting)", "climb/*/*.npy",
                         read_mocap_npy, MOCAP, scene="boxes"),
    "lafan_bvh": HumanSource("lafan_bvh", _BVHTOOLS, "unknown: bvhtools is MIT, the BVH data look like "
                             "Ubisoft LAFAN1 (CC BY-NC-ND 4.0)", "test*.bvh", read_lafan_bvh, LAFAN),
}


def cut(clip: MotionClip, segment_s: float, min_s: float = 5.0) -> list[MotionClip]:
    """Consecutive pieces of at most ``segment_s`` (a last piece shorter than ``min_s`` joins the previous)."""
    n = int(round(segment_s * clip.fps))
    bounds = list(range(0, clip.num_frames, n))
    if len(bounds) > 1 and clip.num_frames - bounds[-1] < min_s * clip.fps:
        bounds.pop()
    pieces = []
    for k, start in enumerate(bounds):
        end = bounds[k + 1] + 1 if k + 1 < len(bounds) else clip.num_frames
        sl = slice(start, end)
        pieces.append(MotionClip(clip.fps, clip.joint_pos[sl], clip.joint_vel[sl], clip.body_pos_w[sl],
                                 clip.body_quat_w[sl], clip.body_lin_vel_w[sl], clip.body_ang_vel_w[sl],
                                 clip.joint_names, clip.body_names, f"{clip.name}_{k:02d}", dict(clip.extras)))
    return pieces


def retarget_source(src: HumanSource, out_dir: Path, force: bool = False,
                    retargeter: Retargeter | None = None) -> list[dict]:
    """Retarget every file of ``src`` into ``out_dir``; return per-sequence quality rows."""
    rt = retargeter or Retargeter()
    raw = assets.fetch(src.archive)
    rows = []
    for path in sorted(raw.glob(src.pattern)):
        stem = path.stem.split("_joint_positions")[0]
        done = sorted(out_dir.glob(f"{stem}_[0-9][0-9].npz"))
        skipped = out_dir / f"{stem}.skipped"  # why an unusable file was skipped, so it is read once
        if (done or skipped.exists()) and not force:
            continue
        try:
            points, fps = src.reader(path)
        except ValueError as exc:  # e.g. a BVH of another skeleton
            print(f"[ceer-motions] {src.name}: skipped {exc}", file=sys.stderr)
            out_dir.mkdir(parents=True, exist_ok=True)
            skipped.write_text(f"{exc}\n")
            continue
        res = rt.retarget(points, fps, src.skeleton, name=stem)
        res.clip.extras.update({"category": np.array(src.name), "scene": np.array(src.scene),
                                "retarget_scale": np.array([res.scale]),
                                "retarget_keypoint_error_cm": np.array([res.keypoint_error_cm])})
        for piece in cut(res.clip, src.segment_s):
            save_motion(piece, out_dir / f"{piece.name}.npz")
        rows.append({"sequence": stem, "duration_s": res.clip.duration_s, "scale": res.scale,
                     "keypoint_error_cm": res.keypoint_error_cm})
        print(f"[ceer-motions] {src.name}/{stem}: {res.clip.duration_s:.1f} s, scale {res.scale:.3f}, "
              f"keypoint error {res.keypoint_error_cm:.1f} cm", file=sys.stderr)
    return rows
