"""Balance of a reference motion: centre of mass, zero-moment point and the feet's support polygon.

A reference the robot can track without falling keeps its zero-moment point (ZMP) inside
the support polygon of the feet on the ground. We use the linear inverted pendulum (LIPM):
with the centre of mass (CoM) at height z_c, the ZMP is p = c - (z_c / g) c'' in the
horizontal plane. Two uses:

* measuring a clip (``support_margin_m``): the signed distance of its LIPM ZMP to the
  support polygon, per frame (``ceer-motions inspect`` prints it);
* planning one (``lipm_com_from_zmp``): the bounded CoM trajectory whose ZMP is a given
  path, which the balanced procedural generator makes its IK follow.

Units: metres, seconds; world frame, z up.
"""

from __future__ import annotations

import numpy as np

from ceer_envs.motion.kinematics import G1Kinematics

GRAVITY_M_S2 = 9.81


def lipm_com_from_zmp(zmp_xy: np.ndarray, dt: float, com_height_m: float) -> np.ndarray:
    """The bounded CoM path of a LIPM whose ZMP follows ``zmp_xy`` (T, 2), sampled every ``dt`` s.

    c'' = w^2 (c - p) with w = sqrt(g / z_c) has one solution that stays bounded both ways:
    c(t) = (w / 2) * integral of exp(-w |t - s|) p(s) ds, a two-sided exponential average of
    the ZMP path (non-causal: the CoM moves before the ZMP does, as a planner's should). The
    path is held at its end values outside [0, T).
    """
    zmp_xy = np.asarray(zmp_xy, dtype=float)
    if zmp_xy.ndim != 2 or zmp_xy.shape[1] != 2:
        raise ValueError(f"zmp_xy: expected shape (T, 2), got {zmp_xy.shape}")
    if dt <= 0 or com_height_m <= 0:
        raise ValueError(f"dt and com_height_m must be positive, got {dt} and {com_height_m}")
    w = np.sqrt(GRAVITY_M_S2 / com_height_m)
    # exact weights of the sampled path held piecewise linear are close to these for w dt << 1
    half = int(np.ceil(12.0 / (w * dt)))  # exp(-12): negligible
    k = np.exp(-w * dt * np.abs(np.arange(-half, half + 1)))
    k /= k.sum()
    padded = np.concatenate((np.repeat(zmp_xy[:1], half, 0), zmp_xy, np.repeat(zmp_xy[-1:], half, 0)))
    return np.stack([np.convolve(padded[:, i], k, mode="valid") for i in range(2)], axis=1)


def zmp_from_com(com_w: np.ndarray, dt: float) -> np.ndarray:
    """LIPM ZMP (T, 2) of a CoM path ``com_w`` (T, 3): p = c_xy - (c_z / g) c_xy''.

    The acceleration is the central second difference (one-sided at the ends)."""
    com_w = np.asarray(com_w, dtype=float)
    acc = np.gradient(np.gradient(com_w[:, :2], dt, axis=0), dt, axis=0)
    return com_w[:, :2] - com_w[:, 2:3] / GRAVITY_M_S2 * acc


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (monotone chain) of 2-D points (N, 2); collinear points dropped."""
    pts = sorted(map(tuple, np.asarray(points, dtype=float)))
    if len(pts) < 3:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def signed_distance_in_polygon(poly: np.ndarray, point: np.ndarray) -> float:
    """Distance of ``point`` to the boundary of the convex, counter-clockwise polygon ``poly``
    (K, 2): positive inside, negative outside. A polygon of one or two points is a point or a
    segment (a point on it is at distance 0)."""
    poly = np.asarray(poly, dtype=float)
    point = np.asarray(point, dtype=float)
    edges = [(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))] if len(poly) > 1 else []
    if not edges:
        return -float(np.linalg.norm(point - poly[0]))

    def to_segment(a, b):
        e = b - a
        s = np.clip(np.dot(point - a, e) / max(np.dot(e, e), 1e-18), 0.0, 1.0)
        return float(np.linalg.norm(point - (a + s * e)))

    nearest = min(to_segment(a, b) for a, b in edges)
    if len(poly) < 3:
        return -nearest
    inside = all((b[0] - a[0]) * (point[1] - a[1]) - (b[1] - a[1]) * (point[0] - a[0]) >= 0 for a, b in edges)
    return nearest if inside else -nearest


def support_margin_m(clip, kinematics: G1Kinematics | None = None, stance_height_m: float = 0.02,
                     com_and_feet: tuple | None = None) -> np.ndarray:
    """Per frame (T,): signed distance (m) of the clip's LIPM ZMP to its support polygon,
    positive inside; NaN where no foot is on the ground.

    The support polygon is the convex hull of the collision capsules of the feet whose lowest
    point is below ``stance_height_m``: the hull of the capsules' axis ends grown by their
    radius (all of a foot's capsules share one radius). ``com_and_feet``: the clip's
    ``G1Kinematics.com_and_feet``, if the caller has it already (one pass over the frames)."""
    kin = kinematics or G1Kinematics.shared()
    com, ends, lowest = com_and_feet if com_and_feet is not None else kin.com_and_feet(clip)
    zmp = zmp_from_com(com, 1.0 / clip.fps)
    radius = float(kin.model.geom_size[kin.foot_geoms()["left"][0], 0])
    out = np.full(len(com), np.nan)
    for i in range(len(com)):
        pts = [ends[side][i] for side in ends if lowest[side][i] < stance_height_m]
        if pts:
            out[i] = signed_distance_in_polygon(convex_hull(np.concatenate(pts)), zmp[i]) + radius
    return out
