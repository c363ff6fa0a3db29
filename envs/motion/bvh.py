"""A BVH reader: hierarchy, channels and forward kinematics to joint positions.

Rotation channels compose in the order listed (``Zrotation Yrotation Xrotation`` is
R = Rz Ry Rx, degrees). A joint with position channels takes them as its translation
(the OFFSET is the rest pose); the others translate by their OFFSET. Positions are
returned in metres with z up (the BVH's y-up frame rotated +90 deg about x).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


class BVHFormatError(ValueError):
    pass


@dataclass
class BVH:
    names: list[str]
    parents: list[int]
    offsets: np.ndarray  # (J, 3)
    channels: list[list[str]]
    frame_time_s: float
    motion: np.ndarray  # (T, total channels)

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time_s


def read_bvh(path: str | Path) -> BVH:
    path = Path(path)
    tokens = path.read_text().split()
    names, parents, offsets, channels = [], [], [], []
    stack: list[int] = []
    i = 0

    def expect(word: str) -> None:
        nonlocal i
        if tokens[i] != word:
            raise BVHFormatError(f"{path}: expected '{word}' at token {i}, got '{tokens[i]}'")
        i += 1

    expect("HIERARCHY")
    end_site = False
    while tokens[i] != "MOTION":
        tok = tokens[i]
        if tok in ("ROOT", "JOINT"):
            names.append(tokens[i + 1])
            parents.append(stack[-1] if stack else -1)
            offsets.append(np.zeros(3))
            channels.append([])
            i += 2
        elif tok == "End":
            end_site = True
            i += 2
        elif tok == "{":
            stack.append(-2 if end_site else len(names) - 1)
            i += 1
        elif tok == "}":
            if stack.pop() == -2:
                end_site = False
            i += 1
        elif tok == "OFFSET":
            if not end_site:
                offsets[-1] = np.array([float(t) for t in tokens[i + 1:i + 4]])
            i += 4
        elif tok == "CHANNELS":
            n = int(tokens[i + 1])
            channels[-1] = tokens[i + 2:i + 2 + n]
            i += 2 + n
        else:
            raise BVHFormatError(f"{path}: unexpected token '{tok}' in the hierarchy")
    expect("MOTION")
    expect("Frames:")
    frames = int(tokens[i])
    i += 1
    expect("Frame")
    expect("Time:")
    frame_time = float(tokens[i])
    i += 1
    nch = sum(len(c) for c in channels)
    values = np.array(tokens[i:i + frames * nch], dtype=float)
    if values.size != frames * nch:
        raise BVHFormatError(f"{path}: {values.size} motion values, expected {frames} frames x {nch} channels")
    return BVH(names, parents, np.array(offsets), channels, frame_time, values.reshape(frames, nch))


def _axis_rotation(axis: str, angle_rad: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    one, zero = np.ones_like(c), np.zeros_like(c)
    if axis == "X":
        m = [[one, zero, zero], [zero, c, -s], [zero, s, c]]
    elif axis == "Y":
        m = [[c, zero, s], [zero, one, zero], [-s, zero, c]]
    else:
        m = [[c, -s, zero], [s, c, zero], [zero, zero, one]]
    return np.moveaxis(np.array(m), (0, 1), (-2, -1))


Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def bvh_positions(bvh: BVH, unit_m: float = 0.01) -> np.ndarray:
    """World positions of every joint, z up, metres. Shape: (T, J, 3)"""
    t, j = bvh.motion.shape[0], len(bvh.names)
    pos = np.zeros((t, j, 3))
    rot = np.zeros((t, j, 3, 3))
    col = 0
    for k in range(j):
        local_t = np.broadcast_to(bvh.offsets[k], (t, 3)).copy()
        local_r = np.broadcast_to(np.eye(3), (t, 3, 3)).copy()
        for ch in bvh.channels[k]:
            v = bvh.motion[:, col]
            col += 1
            if ch.endswith("position"):
                local_t[:, "XYZ".index(ch[0])] = v
            else:
                local_r = local_r @ _axis_rotation(ch[0], np.deg2rad(v))
        p = bvh.parents[k]
        if p < 0:
            pos[:, k], rot[:, k] = local_t, local_r
        else:
            pos[:, k] = pos[:, p] + np.einsum("tij,tj->ti", rot[:, p], local_t)
            rot[:, k] = rot[:, p] @ local_r
    return unit_m * pos @ Y_UP_TO_Z_UP.T
