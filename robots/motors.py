"""Electric motor specs and the joint-space PD gains derived from them.

The armature of a joint is the rotor inertia reflected through the gearbox. For a
two-stage planetary gearbox with stage ratios (1, g1, g2) and inertias (I0, I1, I2)
of the rotor, first-stage and second-stage parts,

    armature = I0 * (g1 * g2)^2 + I1 * g2^2 + I2            [kg m^2]

Position gains are chosen so that the joint behaves as a second-order system of
natural frequency ``w`` and damping ratio ``zeta`` on that armature alone:

    kp = armature * w^2                                     [N m / rad]
    kd = 2 * zeta * armature * w                            [N m s / rad]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

NATURAL_FREQUENCY_RAD_S = 2.0 * math.pi * 10.0
"""Closed-loop natural frequency of every joint: 10 Hz."""

DAMPING_RATIO = 2.0
"""Closed-loop damping ratio of every joint (over-damped)."""


@dataclass(frozen=True)
class MotorSpec:
    """One Unitree joint motor with its two-stage planetary gearbox."""

    name: str
    rotor_inertias_kgm2: tuple[float, float, float]
    """Inertia of the rotor, the first-stage and the second-stage parts."""
    gear_ratios: tuple[float, float, float]
    """Stage ratios; the first is the rotor itself (1)."""
    effort_limit_nm: float
    velocity_limit_rad_s: float

    def __post_init__(self) -> None:
        if self.gear_ratios[0] != 1.0:
            raise ValueError(f"motor {self.name}: the first gear ratio must be 1, got {self.gear_ratios[0]}")

    @property
    def reflected_inertia_kgm2(self) -> float:
        (i0, i1, i2), (_, g1, g2) = self.rotor_inertias_kgm2, self.gear_ratios
        return i0 * (g1 * g2) ** 2 + i1 * g2**2 + i2


# Unitree motor data (rotor inertias in kg m^2, stage ratios, peak torque, speed).
MOTOR_5020 = MotorSpec("5020", (0.139e-4, 0.017e-4, 0.169e-4), (1.0, 1.0 + 46.0 / 18.0, 1.0 + 56.0 / 16.0), 25.0, 37.0)
MOTOR_7520_14 = MotorSpec("7520-14", (0.489e-4, 0.098e-4, 0.533e-4), (1.0, 4.5, 1.0 + 48.0 / 22.0), 88.0, 32.0)
MOTOR_7520_22 = MotorSpec("7520-22", (0.489e-4, 0.109e-4, 0.738e-4), (1.0, 4.5, 5.0), 139.0, 20.0)
MOTOR_4010 = MotorSpec("4010", (0.068e-4, 0.0, 0.0), (1.0, 5.0, 5.0), 5.0, 22.0)


@dataclass(frozen=True)
class JointDrive:
    """The drive of one joint: ``count`` identical motors acting in parallel.

    The G1's waist roll/pitch and ankles are driven through a parallel linkage by
    two 5020 motors. At the nominal configuration the linkage is taken as 1:1, so
    armature, gains and effort limit are twice one motor's.
    """

    motor: MotorSpec
    count: int = 1

    @property
    def armature_kgm2(self) -> float:
        return self.count * self.motor.reflected_inertia_kgm2

    @property
    def effort_limit_nm(self) -> float:
        return self.count * self.motor.effort_limit_nm

    @property
    def velocity_limit_rad_s(self) -> float:
        return self.motor.velocity_limit_rad_s

    @property
    def kp(self) -> float:
        return self.armature_kgm2 * NATURAL_FREQUENCY_RAD_S**2

    @property
    def kd(self) -> float:
        return 2.0 * DAMPING_RATIO * self.armature_kgm2 * NATURAL_FREQUENCY_RAD_S
