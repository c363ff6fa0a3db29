"""Left-right mirror symmetry of observations and actions (for symmetry augmentation).

The G1 is mirror-symmetric about its sagittal (x-z) plane: mirroring swaps each left joint
with its right twin and negates the roll and yaw joints (their axes are x and z), and
maps a vector (x, y, z) of the body or heading frame to (x, -y, z) and a pseudovector
(angular velocity, rotation vector) to (-x, y, -z).

A mirror is a pair ``(perm, sign)`` over a term's values: ``mirrored[i] = sign[i] * x[perm[i]]``.
Each :class:`~ceer_envs.terms.ObsTerm` names its mirror as a function of the term's width
(``mirror=vectors``); :func:`group_mirror` tiles it over the term's history and concatenates
the terms of a group. :func:`action_mirror` mirrors the joint-offset actions.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ceer_robots.g1 import JOINT_NAMES

Mirror = tuple[np.ndarray, np.ndarray]
MirrorSpec = Callable[[int], Mirror]
"""Width of one value of the term -> (perm, sign) of that width."""

VECTOR_SIGN = np.array([1.0, -1.0, 1.0])
PSEUDOVECTOR_SIGN = np.array([-1.0, 1.0, -1.0])
QUAT_SIGN = np.array([1.0, -1.0, 1.0, -1.0])
"""Orientations (w, x, y, z) of the world or body frame: (w, -x, y, -z)."""


def mirror_joint_name(name: str) -> str:
    if name.startswith("left_"):
        return "right_" + name[len("left_"):]
    if name.startswith("right_"):
        return "left_" + name[len("right_"):]
    return name


def _joint_mirror() -> Mirror:
    perm = np.array([JOINT_NAMES.index(mirror_joint_name(n)) for n in JOINT_NAMES])
    sign = np.array([-1.0 if ("_roll_" in n or "_yaw_" in n) else 1.0 for n in JOINT_NAMES])
    return perm, sign


def _blocks(width: int, block: int, what: str) -> int:
    if width % block:
        raise ValueError(f"a {what} mirror needs a multiple of {block} values, got {width}")
    return width // block


def identity(width: int) -> Mirror:
    """Values that mirroring leaves alone (heights, scalars)."""
    return np.arange(width), np.ones(width)


def vectors(width: int) -> Mirror:
    """3-vectors of the body or heading frame: (x, -y, z) each."""
    k = _blocks(width, 3, "vector")
    return np.arange(width), np.tile(VECTOR_SIGN, k)


def pseudovectors(width: int) -> Mirror:
    """Angular velocities and rotation vectors: (-x, y, -z) each."""
    k = _blocks(width, 3, "pseudovector")
    return np.arange(width), np.tile(PSEUDOVECTOR_SIGN, k)


def joints(width: int) -> Mirror:
    """Values per joint in ``JOINT_NAMES`` order (positions, velocities, targets, torques, actions)."""
    k = _blocks(width, len(JOINT_NAMES), "joint")
    perm, sign = _joint_mirror()
    return np.concatenate([perm + i * len(perm) for i in range(k)]), np.tile(sign, k)


def planar_pose(width: int) -> Mirror:
    """Planar poses (x, y, yaw) of the heading frame: (x, -y, -yaw) each."""
    k = _blocks(width, 3, "planar pose")
    return np.arange(width), np.tile(np.array([1.0, -1.0, -1.0]), k)


def point_vectors(points: Sequence[str]) -> MirrorSpec:
    """3-vectors of named points (``left_*`` and ``right_*`` swap), e.g. forces at both hands and the torso."""
    names = list(points)

    def spec(width: int) -> Mirror:
        if width != 3 * len(names):
            raise ValueError(f"point_vectors{tuple(names)}: expected {3 * len(names)} values, got {width}")
        src = [names.index(mirror_joint_name(n)) for n in names]
        perm = np.concatenate([np.arange(3) + 3 * s for s in src])
        return perm, np.tile(VECTOR_SIGN, len(names))

    return spec


def ee_root_command(width: int) -> Mirror:
    """The 16-D EE-root command: root x, y, z, yaw, then per hand (left, right) x, y, z, rx, ry, rz."""
    if width != 16:
        raise ValueError(f"an EE-root command mirror needs 16 values, got {width}")
    perm = np.array([0, 1, 2, 3, *range(10, 16), *range(4, 10)])
    hand = np.concatenate((VECTOR_SIGN, PSEUDOVECTOR_SIGN))
    return perm, np.concatenate(([1.0, -1.0, 1.0, -1.0], hand, hand))


def group_mirror(terms: dict, widths: dict[str, int], group: str = "") -> Mirror:
    """(perm, sign) of a whole observation group. ``terms``: name -> ObsTerm (with ``mirror``
    and ``history``); ``widths``: name -> width of one value. Raises if a term has no mirror."""
    perms, signs, start = [], [], 0
    for name, term in terms.items():
        if term.mirror is None:
            raise ValueError(f"observation group {group!r}: term {name!r} has no mirror (ObsTerm.mirror)")
        width = widths[name]
        try:
            perm, sign = term.mirror(width)
        except ValueError as exc:
            raise ValueError(f"observation group {group!r}: term {name!r}: {exc}") from None
        for h in range(term.history):
            perms.append(perm + start + h * width)
            signs.append(sign)
        start += term.history * width
    return np.concatenate(perms).astype(np.int64), np.concatenate(signs).astype(np.float32)


def action_mirror() -> Mirror:
    perm, sign = joints(len(JOINT_NAMES))
    return perm.astype(np.int64), sign.astype(np.float32)


def apply(x: np.ndarray, mirror: Mirror) -> np.ndarray:
    """Mirrored copy of ``x`` (..., width)."""
    perm, sign = mirror
    return x[..., perm] * sign
