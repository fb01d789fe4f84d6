"""ZMP-force distribution (paper §IV, ``shared/design/method.md`` §3).

Splits the commanded whole-body ZMP and the LIPM net force
F = M (ω²(x_c − x_z), ω²(y_c − y_z), g) between the feet, enforcing the support
constraints first. All points are world-frame 2-vectors on the ground plane (m);
foot poses are (x, y, yaw) of the sole centre (m, m, rad); forces N.

Double support (DSP), before any projection (``split_double_support``): with
u the unit vector from P_R to P_L, t = (P_ZMP − P_R)·u / ‖P_R P_L‖ (signed, t = ‖P_R P°‖ /
‖P_R P_L‖ between the feet) and h the signed offset of the ZMP from the feet line,

    F^z_L = t F_z,  F^z_R = (1 − t) F_z,
    P_CoP_L = N + (P_ZMP − P_R) / (2t),  P_CoP_R = N + (P_ZMP − P_L) / (2(1 − t))

so each CoP lies on the perpendicular to the feet line at its foot ((L), (R)) and
both feet carry half of the moment about the feet line (F_R a_R = F_L a_L = F_z h/2),
which minimizes Σ (ankle torque)² subject to Σ F_z,i = F_z and Σ F_z,i (CoP_i − ZMP) = 0.

Support constraints (``project_zmp``):
- SSP: the ZMP goes to the closest point of the stance-foot polygon.
- DSP: between (R) and (L) (0 ≤ t ≤ 1) the ZMP goes to the closest point of the
  reduced convex hull P1_R P2_R P2_L P1_L ([P1_i P2_i] = (i) ∩ foot polygon i);
  beyond (R) or (L) it goes to the closest point of that foot's polygon, which then
  carries all the weight.

One addition to the paper (``ForceDistributor``): the reduced hull is *necessary* for
CoPs inside their segments but not sufficient for the equal-moment split (near one
foot the lightly loaded foot's CoP offset h/(2t) grows without bound). So the
per-foot moments are chosen by the same least-squares criterion *with* the bounds
a_i ∈ [P1_i, P2_i]: m_R = clip(F_z h / 2, feasible interval), m_L = F_z h − m_R. This
equals the paper's split whenever the latter is feasible, and always keeps both CoPs
on their feet with the ZMP equation exact.

Tangential forces are split in the same ratio as the vertical ones. Per-foot targets
μ^c_i = [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] are expressed in each sole frame (forces and
CoP rotated by −yaw, CoP relative to the sole centre; feet assumed level), Γ_z = 0.

Public API
----------
- ``DistributionConfig`` (mass, gravity, com_height, foot size, margin)
- ``split_double_support(zmp, p_R, p_L, total_fz) -> (fz_R, fz_L, cop_R, cop_L)``
- ``foot_polygon(center, yaw, length, width, margin=0) -> (4, 2)`` CCW corners
- ``closest_point_in_polygon(p, poly) -> (2,)`` (p itself when inside)
- ``line_segment_in_polygon(point, direction, poly) -> (P1, P2)``
- ``reduced_support_hull(pose_R, pose_L, length, width, margin=0) -> (4, 2)``
- ``project_zmp(zmp, phase, stance, pose_R, pose_L, length, width, margin=0)
  -> (zmp_s, support)`` with support in {"both", "right", "left"}
- ``ForceDistributor(config).distribute(zmp_cmd, com, phase, stance, pose_R, pose_L)
  -> DistributionResult``
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SIDES = ("right", "left")
PHASES = ("dsp", "ssp")


@dataclass
class DistributionConfig:
    """Parameters of the ZMP-force distribution.

    mass: robot mass M (kg); gravity: g (m/s²); com_height: z_c (m), ω² = g / z_c.
    foot_length, foot_width: the rectangular sole footprint (m), HRP-4's 0.224 × 0.13.
    margin: the support polygons are shrunk by this distance on every side (m), a
        safety margin for the CoP (0 = the paper's foot shape).
    min_feet_distance: below this distance between the sole centres (m) the DSP split
        is undefined and a ``ValueError`` is raised.
    """

    mass: float = 39.0
    gravity: float = 9.81
    com_height: float = 0.78
    foot_length: float = 0.224
    foot_width: float = 0.13
    margin: float = 0.0
    min_feet_distance: float = 0.05


def _vec2(name: str, v) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (2,):
        raise ValueError(f"{name} must be a 2-vector (x, y) in m, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


def _pose(name: str, v) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"{name} must be a foot pose (x, y, yaw) in m, m, rad, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def split_double_support(zmp, p_R, p_L, total_fz: float):
    """Ankle-torque-minimizing split of (ZMP, F_z) between two feet (method.md §3).

    zmp, p_R, p_L: world 2-vectors (m), the ZMP and the sole centres; total_fz (N).
    Returns (fz_R, fz_L, cop_R, cop_L) with cop_* world 2-vectors (m). No projection
    is applied: a ZMP beyond (R)/(L) gives a negative force on the far foot. A foot
    with zero force gets its CoP at its sole centre.
    """
    zmp, p_R, p_L = _vec2("zmp", zmp), _vec2("p_R", p_R), _vec2("p_L", p_L)
    total_fz = float(total_fz)
    if not math.isfinite(total_fz):
        raise ValueError(f"total_fz must be finite (N), got {total_fz!r}")
    d = p_L - p_R
    dist = float(np.hypot(*d))
    if dist < 1e-6:
        raise ValueError(f"the sole centres coincide (distance {dist:.3g} m): the DSP split needs two distinct feet")
    u = d / dist
    n = np.array([-u[1], u[0]])
    r = zmp - p_R
    t = float(r @ u) / dist
    h = float(r @ n)
    fz_L = total_fz * t
    fz_R = total_fz - fz_L
    cop_L = p_L + (h / (2.0 * t)) * n if abs(t) > 1e-12 else p_L.copy()
    cop_R = p_R + (h / (2.0 * (1.0 - t))) * n if abs(1.0 - t) > 1e-12 else p_R.copy()
    return fz_R, fz_L, cop_R, cop_L


def foot_polygon(center, yaw: float, length: float, width: float, margin: float = 0.0) -> np.ndarray:
    """(4, 2) corners of the rectangular footprint, counter-clockwise from the rear
    right, world frame (m). ``margin`` (m) shrinks it on every side."""
    center = _vec2("center", center)
    a = length / 2.0 - margin
    b = width / 2.0 - margin
    if a <= 0 or b <= 0:
        raise ValueError(f"margin {margin} m leaves no support area on a {length} x {width} m foot")
    local = np.array([[-a, -b], [a, -b], [a, b], [-a, b]])
    return center + local @ _rot(yaw).T


def _ccw(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    area2 = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return poly if area2 >= 0 else poly[::-1].copy()


def _inside(p: np.ndarray, poly: np.ndarray, tol: float = 1e-12) -> bool:
    e = np.roll(poly, -1, axis=0) - poly
    w = p - poly
    cross = e[:, 0] * w[:, 1] - e[:, 1] * w[:, 0]
    return bool(np.all(cross >= -tol))


def _closest_on_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    L2 = float(ab @ ab)
    if L2 == 0.0:
        return a.copy()
    s = min(1.0, max(0.0, float((p - a) @ ab) / L2))
    return a + s * ab


def closest_point_in_polygon(p, poly) -> np.ndarray:
    """The point of the convex polygon ``poly`` (k, 2) closest to p: p itself when
    inside (boundary included), else the nearest point of the boundary."""
    p = _vec2("point", p)
    poly = _ccw(np.asarray(poly, dtype=float))
    if _inside(p, poly):
        return p.copy()
    best, best_d = None, math.inf
    for i in range(len(poly)):
        q = _closest_on_segment(p, poly[i], poly[(i + 1) % len(poly)])
        dq = float(np.sum((q - p) ** 2))
        if dq < best_d:
            best, best_d = q, dq
    return best


def line_segment_in_polygon(point, direction, poly):
    """(P1, P2): the chord of the convex polygon on the line point + s·direction,
    P1 at the smaller s (Cyrus–Beck clipping). Raises ``ValueError`` if the line
    misses the polygon."""
    point, direction = _vec2("point", point), _vec2("direction", direction)
    poly = _ccw(np.asarray(poly, dtype=float))
    lo, hi = -math.inf, math.inf
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        e = b - a
        inward = np.array([-e[1], e[0]])  # left normal of a CCW edge points inside
        num = float((point - a) @ inward)  # >= 0 inside
        den = float(direction @ inward)
        if abs(den) < 1e-15:
            if num < 0:
                raise ValueError("the line does not cross the foot polygon")
            continue
        s = -num / den
        if den > 0:
            lo = max(lo, s)
        else:
            hi = min(hi, s)
    if lo > hi:
        raise ValueError("the line does not cross the foot polygon")
    return point + lo * direction, point + hi * direction


def _feet_frame(p_R: np.ndarray, p_L: np.ndarray, min_dist: float):
    d = p_L - p_R
    dist = float(np.hypot(*d))
    if dist < min_dist:
        raise ValueError(
            f"the sole centres are {dist:.3f} m apart: double support needs at least {min_dist} m"
        )
    u = d / dist
    return u, np.array([-u[1], u[0]]), dist


def _perpendicular_segments(pose_R, pose_L, length, width, margin, min_dist=1e-6):
    p_R, p_L = pose_R[:2], pose_L[:2]
    u, n, dist = _feet_frame(p_R, p_L, min_dist)
    poly_R = foot_polygon(p_R, pose_R[2], length, width, margin)
    poly_L = foot_polygon(p_L, pose_L[2], length, width, margin)
    seg_R = line_segment_in_polygon(p_R, n, poly_R)
    seg_L = line_segment_in_polygon(p_L, n, poly_L)
    return u, n, dist, poly_R, poly_L, seg_R, seg_L


def reduced_support_hull(pose_R, pose_L, length: float, width: float, margin: float = 0.0) -> np.ndarray:
    """(4, 2) CCW polygon P1_R P2_R P2_L P1_L (world, m): the DSP region of the ZMP for
    which each CoP can stay on its perpendicular (R)/(L) inside its foot."""
    pose_R, pose_L = _pose("pose_R", pose_R), _pose("pose_L", pose_L)
    *_, seg_R, seg_L = _perpendicular_segments(pose_R, pose_L, length, width, margin)
    return _ccw(np.array([seg_R[0], seg_R[1], seg_L[1], seg_L[0]]))


def project_zmp(zmp, phase: str, stance, pose_R, pose_L, length: float, width: float, margin: float = 0.0,
                min_feet_distance: float = 1e-6):
    """Support-area projection of the commanded ZMP (paper §IV-B).

    phase "ssp": onto the stance foot (``stance`` "right"/"left"); "dsp": onto the
    reduced hull between (R) and (L), beyond them onto the nearer foot. Returns
    (zmp_s (2,), support) with support "both", "right" or "left" (who carries the
    weight). Poses (x, y, yaw) in m, m, rad; sizes in m.
    """
    zmp = _vec2("zmp", zmp)
    pose_R, pose_L = _pose("pose_R", pose_R), _pose("pose_L", pose_L)
    if phase not in PHASES:
        raise ValueError(f"phase must be one of {PHASES}, got {phase!r}")
    if phase == "ssp":
        if stance not in SIDES:
            raise ValueError(f"in SSP the stance foot must be one of {SIDES}, got {stance!r}")
        pose = pose_R if stance == "right" else pose_L
        return closest_point_in_polygon(zmp, foot_polygon(pose[:2], pose[2], length, width, margin)), stance
    u, n, dist, poly_R, poly_L, seg_R, seg_L = _perpendicular_segments(
        pose_R, pose_L, length, width, margin, min_feet_distance
    )
    t = float((zmp - pose_R[:2]) @ u) / dist
    if t < 0.0:
        return closest_point_in_polygon(zmp, poly_R), "right"
    if t > 1.0:
        return closest_point_in_polygon(zmp, poly_L), "left"
    hull = _ccw(np.array([seg_R[0], seg_R[1], seg_L[1], seg_L[0]]))
    return closest_point_in_polygon(zmp, hull), "both"


@dataclass
class DistributionResult:
    """Output of ``ForceDistributor.distribute`` (world frame unless said otherwise).

    zmp: the projected ZMP P^s_ZMP (2,) m; projected: whether it moved (> 1e-12 m);
    support: "both", "right" or "left"; fz: (F_z,R, F_z,L) N;
    cop_R, cop_L: (2,) m (a foot without load gets its sole centre);
    force_R, force_L: (3,) N, world frame;
    mu_R, mu_L: (6,) [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] in each sole frame (N, m, N·m);
    loaded_R, loaded_L: whether the foot is meant to carry load (F_z > 0).
    """

    zmp: np.ndarray
    projected: bool
    support: str
    fz: np.ndarray
    cop_R: np.ndarray
    cop_L: np.ndarray
    force_R: np.ndarray
    force_L: np.ndarray
    mu_R: np.ndarray
    mu_L: np.ndarray
    loaded_R: bool
    loaded_L: bool


def _mu_in_sole(force_w: np.ndarray, cop_w: np.ndarray, pose: np.ndarray) -> np.ndarray:
    Rt = _rot(pose[2]).T
    f_xy = Rt @ force_w[:2]
    cop = Rt @ (cop_w - pose[:2])
    return np.array([f_xy[0], f_xy[1], force_w[2], cop[0], cop[1], 0.0])


class ForceDistributor:
    """Projection + ankle-torque-minimizing split + per-foot targets (module docstring)."""

    def __init__(self, config: DistributionConfig | None = None):
        self.config = config or DistributionConfig()
        c = self.config
        for name in ("mass", "gravity", "com_height", "foot_length", "foot_width", "min_feet_distance"):
            v = getattr(c, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"DistributionConfig.{name} must be a positive number, got {v!r}")
        if not (math.isfinite(c.margin) and 0 <= c.margin < min(c.foot_length, c.foot_width) / 2):
            raise ValueError(
                f"DistributionConfig.margin must be in [0, {min(c.foot_length, c.foot_width) / 2}) m, got {c.margin!r}"
            )
        self.omega2 = c.gravity / c.com_height

    def net_force(self, com, zmp) -> np.ndarray:
        """F = M (ω²(c − z), g) (3,) N, the LIPM ground reaction for COM c and ZMP z (m)."""
        c = self.config
        return c.mass * np.array([*(self.omega2 * (_vec2("com", com) - _vec2("zmp", zmp))), c.gravity])

    def distribute(self, zmp_cmd, com, phase: str, stance, pose_R, pose_L) -> DistributionResult:
        """zmp_cmd, com: world 2-vectors (m); phase "dsp"/"ssp"; stance "right"/"left"
        (used in SSP); pose_R, pose_L: (x, y, yaw) of the sole centres (m, m, rad)."""
        c = self.config
        zmp_cmd = _vec2("zmp_cmd", zmp_cmd)
        pose_R, pose_L = _pose("pose_R", pose_R), _pose("pose_L", pose_L)
        zmp_s, support = project_zmp(
            zmp_cmd, phase, stance, pose_R, pose_L, c.foot_length, c.foot_width, c.margin, c.min_feet_distance
        )
        F = self.net_force(com, zmp_s)
        total = F[2]
        p_R, p_L = pose_R[:2], pose_L[:2]
        if support == "right":
            fz_R, fz_L, cop_R, cop_L = total, 0.0, zmp_s.copy(), p_L.copy()
        elif support == "left":
            fz_R, fz_L, cop_R, cop_L = 0.0, total, p_R.copy(), zmp_s.copy()
        else:
            fz_R, fz_L, cop_R, cop_L = self._bounded_split(zmp_s, pose_R, pose_L, total)
        ratio_R, ratio_L = fz_R / total, fz_L / total
        force_R = np.array([ratio_R * F[0], ratio_R * F[1], fz_R])
        force_L = np.array([ratio_L * F[0], ratio_L * F[1], fz_L])
        return DistributionResult(
            zmp=zmp_s,
            projected=bool(np.hypot(*(zmp_s - zmp_cmd)) > 1e-12),
            support=support,
            fz=np.array([fz_R, fz_L]),
            cop_R=cop_R,
            cop_L=cop_L,
            force_R=force_R,
            force_L=force_L,
            mu_R=_mu_in_sole(force_R, cop_R, pose_R),
            mu_L=_mu_in_sole(force_L, cop_L, pose_L),
            loaded_R=fz_R > 0.0,
            loaded_L=fz_L > 0.0,
        )

    def _bounded_split(self, zmp, pose_R, pose_L, total):
        """Equal-moment split with each CoP kept on its segment [P1_i P2_i]."""
        c = self.config
        u, n, dist, _, _, seg_R, seg_L = _perpendicular_segments(
            pose_R, pose_L, c.foot_length, c.foot_width, c.margin, c.min_feet_distance
        )
        p_R, p_L = pose_R[:2], pose_L[:2]
        r = zmp - p_R
        t = min(1.0, max(0.0, float(r @ u) / dist))
        h = float(r @ n)
        fz_L = total * t
        fz_R = total - fz_L
        lo_R, hi_R = sorted(float((s - p_R) @ n) for s in seg_R)
        lo_L, hi_L = sorted(float((s - p_L) @ n) for s in seg_L)
        M = total * h  # total moment about the feet line, N·m
        m_lo = max(fz_R * lo_R, M - fz_L * hi_L)
        m_hi = min(fz_R * hi_R, M - fz_L * lo_L)
        m_R = min(max(0.5 * M, m_lo), m_hi) if m_lo <= m_hi else 0.5 * (m_lo + m_hi)
        m_L = M - m_R
        a_R = m_R / fz_R if fz_R > 1e-9 * total else 0.0
        a_L = m_L / fz_L if fz_L > 1e-9 * total else 0.0
        return fz_R, fz_L, p_R + a_R * n, p_L + a_L * n
