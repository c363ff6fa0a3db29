"""Keyboard teleoperation in the EE-root space (paper IV-B): keys move the root target and the hands.

The root is driven by velocities, which the command carries as the motion over its horizon (the
arc they trace, ``ceer_envs.command.root_motion_from_velocity``); the hands are one symmetric target, as in the
paper's rule for symmetric grasps: both hands share x (forward) and z (up), y (left) is mirrored,
and each keeps its standing orientation. Hand positions are in the root target's heading frame.

======  =====================================  ======  ==================================
key     action                                 key     action
======  =====================================  ======  ==================================
W / S   walk forward / back (+-0.1 m/s)        I / K   hands forward / back (+-2 cm)
A / D   step left / right (+-0.1 m/s)          J / L   hands apart / together (+-2 cm each)
Q / E   turn left / right (+-0.1 rad/s)        U / O   hands up / down (+-2 cm)
SPACE   stop walking and turning               R / F   pelvis up / down (+-2 cm)
H       hands and pelvis back to standing
======  =====================================  ======  ==================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ceer_envs.command import COLUMNS, root_motion_from_velocity

STEP_M_S = 0.1
STEP_RAD_S = 0.1
STEP_M = 0.02
MAX_SPEED_M_S = (0.6, 0.3)
"""Largest forward and sideways speeds (m/s)."""
MAX_YAW_RATE_RAD_S = 0.8
HAND_X_M = (0.05, 0.65)
"""Range of the hands' forward position (m, heading frame)."""
HAND_HALF_WIDTH_M = (0.05, 0.45)
"""Range of each hand's distance from the pelvis's sagittal plane (m)."""
HAND_Z_M = (-0.45, 0.55)
"""Range of the hands' height relative to the pelvis target (m)."""
PELVIS_OFFSET_M = (-0.2, 0.05)
"""Range of the pelvis height relative to standing (m)."""

KEYS = {
    "W": ("vx", +STEP_M_S), "S": ("vx", -STEP_M_S), "A": ("vy", +STEP_M_S), "D": ("vy", -STEP_M_S),
    "Q": ("wz", +STEP_RAD_S), "E": ("wz", -STEP_RAD_S),
    "I": ("hand_x", +STEP_M), "K": ("hand_x", -STEP_M), "J": ("hand_half_width", +STEP_M),
    "L": ("hand_half_width", -STEP_M), "U": ("hand_z", +STEP_M), "O": ("hand_z", -STEP_M),
    "R": ("pelvis_offset", +STEP_M), "F": ("pelvis_offset", -STEP_M),
}
"""Each key's field of :class:`KeyboardTeleop` and its step; SPACE and H are handled apart."""
GLFW_KEYS = {32: "SPACE", **{ord(k): k for k in (*KEYS, "H")}}
"""GLFW key codes (the MuJoCo viewer's key callback) of the keys."""


@dataclass
class KeyboardTeleop:
    """The teleoperation state; :meth:`command` is the EE-root command it stands for."""

    standing: np.ndarray
    """A standing command (16,): the pelvis height and the hands' standing poses (its root motion is ignored)."""
    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0
    hand_x: float = 0.0
    hand_half_width: float = 0.0
    hand_z: float = 0.0
    pelvis_offset: float = 0.0

    def __post_init__(self) -> None:
        self.standing = np.asarray(self.standing, dtype=float).reshape(len(COLUMNS))
        self.home()

    def home(self) -> None:
        """Hands and pelvis back to the standing command's (the hands' mean x and z, their mean half width)."""
        s = self.standing
        self.hand_x = float(np.clip((s[4] + s[10]) / 2, *HAND_X_M))
        self.hand_half_width = float(np.clip((s[5] - s[11]) / 2, *HAND_HALF_WIDTH_M))
        self.hand_z = float(np.clip((s[6] + s[12]) / 2, *HAND_Z_M))
        self.pelvis_offset = 0.0

    def press(self, key: str) -> bool:
        """Apply a key (a letter of ``KEYS``, ``SPACE`` or ``H``, any case); False if it means nothing."""
        key = key.upper()
        if key == "SPACE":
            self.vx = self.vy = self.wz = 0.0
            return True
        if key == "H":
            self.home()
            return True
        if key not in KEYS:
            return False
        name, step = KEYS[key]
        limits = {"vx": (-MAX_SPEED_M_S[0], MAX_SPEED_M_S[0]), "vy": (-MAX_SPEED_M_S[1], MAX_SPEED_M_S[1]),
                  "wz": (-MAX_YAW_RATE_RAD_S, MAX_YAW_RATE_RAD_S), "hand_x": HAND_X_M,
                  "hand_half_width": HAND_HALF_WIDTH_M, "hand_z": HAND_Z_M, "pelvis_offset": PELVIS_OFFSET_M}[name]
        setattr(self, name, float(np.clip(round(getattr(self, name) + step, 6), *limits)))
        return True

    def command(self) -> np.ndarray:
        """The EE-root command (16,) of the current state."""
        out = self.standing.copy()
        dx, dy, dyaw = root_motion_from_velocity(np.array([[self.vx, self.vy]]), np.array([self.wz]))[0]
        out[0:4] = (dx, dy, self.standing[2] + self.pelvis_offset, dyaw)
        out[4:7] = (self.hand_x, self.hand_half_width, self.hand_z)
        out[10:13] = (self.hand_x, -self.hand_half_width, self.hand_z)
        return out


def parse_key_script(text: str) -> dict[int, list[str]]:
    """A scripted key sequence ``"STEP:KEY,STEP:KEY,..."`` (policy steps from 0) as keys per step;
    a bad entry is an error naming it."""
    out: dict[int, list[str]] = {}
    for entry in filter(None, (e.strip() for e in text.split(","))):
        step, _, key = entry.partition(":")
        if not step.strip().isdigit() or key.strip().upper() not in (*KEYS, "SPACE", "H"):
            raise ValueError(f"--keys: entry {entry!r}; expected STEP:KEY with STEP a policy step (0, 1, ...) and "
                             f"KEY one of {', '.join((*KEYS, 'SPACE', 'H'))}")
        out.setdefault(int(step), []).append(key.strip().upper())
    return out
