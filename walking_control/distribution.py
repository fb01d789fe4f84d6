"""ZMP-force distribution (paper §IV, ``docs/controller.md`` §3).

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

from sole_fem.checks import floats, number, pose3, vec2
from sole_fem.gait import PHASES, SIDES
from sole_fem.geometry import rot_z


@dataclass
class DistributionConfig:
    """Parameters of the ZMP-force distribution.

    mass: robot mass M (kg); gravity: g (m/s²); com_height: z_c (m), ω² = g / z_c.
    foot_length, foot_width: the rectangular sole footprint (m), HRP-4's 0.224 × 0.13.
    margin: the support polygons are shrunk by this distance on every side (m), a
        safety margin for the CoP (0 = the paper's foot shape).
    min_feet_distance: below this distance between the sole centres (m) the DSP split
        is undefined: ``ForceDistributor`` then puts everything on the stance foot, as in
        SSP, and flags the result ``degenerate`` (feet that close mean a bad foot estimate,
        not a reason to stop a walking robot).
    """

    mass: float = 39.0
    gravity: float = 9.81
    com_height: float = 0.78
    foot_length: float = 0.224
    foot_width: float = 0.13
    margin: float = 0.0
    min_feet_distance: float = 0.05

    def __post_init__(self) -> None:
        for name in ("mass", "gravity", "com_height", "foot_length", "foot_width", "min_feet_distance"):
            number(f"DistributionConfig.{name}", getattr(self, name), positive=True)
        half = min(self.foot_length, self.foot_width) / 2
        if not (math.isfinite(self.margin) and 0 <= self.margin < half):
            raise ValueError(f"DistributionConfig.margin must be in [0, {half}) m, got {self.margin!r}")


def split_double_support(zmp, p_R, p_L, total_fz: float):
    """Ankle-torque-minimizing split of (ZMP, F_z) between two feet (``docs/controller.md`` §3).

    zmp, p_R, p_L: world 2-vectors (m), the ZMP and the sole centres; total_fz (N).
    Returns (fz_R, fz_L, cop_R, cop_L) with cop_* world 2-vectors (m). No projection
    is applied: a ZMP beyond (R)/(L) gives a negative force on the far foot. A foot
    with zero force gets its CoP at its sole centre.
    """
    zmp, p_R, p_L = vec2("zmp", zmp), vec2("p_R", p_R), vec2("p_L", p_L)
    total_fz = float(total_fz)
    if not math.isfinite(total_fz) or total_fz < 0:
        raise ValueError(f"total_fz must be a finite force >= 0 N (the ground only pushes), got {total_fz!r}")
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
    center = vec2("center", center)
    a = length / 2.0 - margin
    b = width / 2.0 - margin
    if a <= 0 or b <= 0:
        raise ValueError(f"margin {margin} m leaves no support area on a {length} x {width} m foot")
    local = np.array([[-a, -b], [a, -b], [a, b], [-a, b]])
    return center + local @ rot_z(yaw)[:2, :2].T


def _ccw(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    area2 = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return poly if area2 >= 0 else poly[::-1].copy()


def _closest_xy(px: float, py: float, verts) -> tuple:
    """Closest point of a convex CCW polygon (list of (x, y)) to (px, py): (qx, qy, inside)."""
    n = len(verts)
    inside = True
    for i in range(n):
        ax, ay = verts[i]
        bx, by = verts[(i + 1) % n]
        if (bx - ax) * (py - ay) - (by - ay) * (px - ax) < 0.0:
            inside = False
            break
    if inside:
        return px, py, True
    best = (px, py)
    best_d = math.inf
    for i in range(n):
        ax, ay = verts[i]
        bx, by = verts[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        L2 = ex * ex + ey * ey
        s = 0.0 if L2 == 0.0 else min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / L2))
        qx, qy = ax + s * ex, ay + s * ey
        d = (qx - px) ** 2 + (qy - py) ** 2
        if d < best_d:
            best, best_d = (qx, qy), d
    return best[0], best[1], False


def closest_point_in_polygon(p, poly) -> np.ndarray:
    """The point of the convex polygon ``poly`` (k, 2) closest to p: p itself when
    inside (boundary included), else the nearest point of the boundary."""
    p = vec2("point", p)
    poly = _ccw(np.asarray(poly, dtype=float))
    qx, qy, _ = _closest_xy(float(p[0]), float(p[1]), [tuple(v) for v in poly.tolist()])
    return np.array([qx, qy])


def line_segment_in_polygon(point, direction, poly):
    """(P1, P2): the chord of the convex polygon on the line point + s·direction,
    P1 at the smaller s (Cyrus–Beck clipping). Raises ``ValueError`` if the line
    misses the polygon."""
    point, direction = vec2("point", point), vec2("direction", direction)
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


def _rect_verts(cx: float, cy: float, yaw: float, a: float, b: float) -> list:
    """CCW corners of the half-sizes a × b rectangle at (cx, cy), rotated by yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    return [(cx + c * x - s * y, cy + s * x + c * y) for x, y in ((-a, -b), (a, -b), (a, b), (-a, b))]


def _rect_chord(yaw: float, nx: float, ny: float, a: float, b: float) -> float:
    """Half-length of the chord through the centre of a rectangle (half-sizes a, b,
    rotated by yaw) along the unit direction (nx, ny)."""
    c, s = math.cos(yaw), math.sin(yaw)
    lx, ly = abs(c * nx + s * ny), abs(-s * nx + c * ny)
    return min(a / lx if lx > 1e-15 else math.inf, b / ly if ly > 1e-15 else math.inf)


class _Geometry:
    """Feet line, perpendiculars and chords of one DSP configuration."""

    __slots__ = ("rx", "ry", "lx", "ly", "ux", "uy", "nx", "ny", "dist", "hR", "hL")

    def __init__(self, pose_R, pose_L, a: float, b: float, min_dist: float):
        self.rx, self.ry, yaw_R = pose_R
        self.lx, self.ly, yaw_L = pose_L
        dx, dy = self.lx - self.rx, self.ly - self.ry
        dist = math.hypot(dx, dy)
        if dist < min_dist:
            raise ValueError(f"the sole centres are {dist:.3f} m apart: double support needs at least {min_dist} m")
        self.dist = dist
        self.ux, self.uy = dx / dist, dy / dist
        self.nx, self.ny = -self.uy, self.ux
        self.hR = _rect_chord(yaw_R, self.nx, self.ny, a, b)
        self.hL = _rect_chord(yaw_L, self.nx, self.ny, a, b)

    def t_h(self, zx: float, zy: float) -> tuple:
        """(t, h): position of a point along R→L (0 at P_R, 1 at P_L) and its offset (m)."""
        rx, ry = zx - self.rx, zy - self.ry
        return (rx * self.ux + ry * self.uy) / self.dist, rx * self.nx + ry * self.ny

    def hull(self) -> list:
        """Reduced hull P1_R P2_R P2_L P1_L as (P_R + h_R n, P_R − h_R n, P_L − h_L n,
        P_L + h_L n): counter-clockwise since n is u turned left."""
        return [
            (self.rx + self.hR * self.nx, self.ry + self.hR * self.ny),
            (self.rx - self.hR * self.nx, self.ry - self.hR * self.ny),
            (self.lx - self.hL * self.nx, self.ly - self.hL * self.ny),
            (self.lx + self.hL * self.nx, self.ly + self.hL * self.ny),
        ]


def _half_sizes(length: float, width: float, margin: float) -> tuple:
    a, b = length / 2.0 - margin, width / 2.0 - margin
    if a <= 0 or b <= 0:
        raise ValueError(f"margin {margin} m leaves no support area on a {length} x {width} m foot")
    return a, b


def _perpendicular_segments(pose_R, pose_L, length, width, margin, min_dist=1e-6):
    a, b = _half_sizes(length, width, margin)
    g = _Geometry(tuple(map(float, pose_R)), tuple(map(float, pose_L)), a, b, min_dist)
    n = np.array([g.nx, g.ny])
    p_R, p_L = np.array([g.rx, g.ry]), np.array([g.lx, g.ly])
    return (p_R - g.hR * n, p_R + g.hR * n), (p_L - g.hL * n, p_L + g.hL * n)


def reduced_support_hull(pose_R, pose_L, length: float, width: float, margin: float = 0.0) -> np.ndarray:
    """(4, 2) CCW polygon P1_R P2_R P2_L P1_L (world, m): the DSP region of the ZMP for
    which each CoP can stay on its perpendicular (R)/(L) inside its foot."""
    pose_R, pose_L = pose3("pose_R", pose_R), pose3("pose_L", pose_L)
    seg_R, seg_L = _perpendicular_segments(pose_R, pose_L, length, width, margin)
    return _ccw(np.array([seg_R[0], seg_R[1], seg_L[1], seg_L[0]]))


def _project(zx, zy, phase, stance, pose_R, pose_L, a, b, min_dist):
    """Float core of ``project_zmp``: (qx, qy, support, geometry or None)."""
    if phase == "ssp":
        if stance not in SIDES:
            raise ValueError(f"in SSP the stance foot must be one of {SIDES}, got {stance!r}")
        x, y, yaw = pose_R if stance == "right" else pose_L
        qx, qy, _ = _closest_xy(zx, zy, _rect_verts(x, y, yaw, a, b))
        return qx, qy, stance, None
    if phase != "dsp":
        raise ValueError(f"phase must be one of {PHASES}, got {phase!r}")
    g = _Geometry(pose_R, pose_L, a, b, min_dist)
    t, _ = g.t_h(zx, zy)
    if t < 0.0:
        qx, qy, _ = _closest_xy(zx, zy, _rect_verts(*pose_R, a, b))
        return qx, qy, "right", g
    if t > 1.0:
        qx, qy, _ = _closest_xy(zx, zy, _rect_verts(*pose_L, a, b))
        return qx, qy, "left", g
    qx, qy, _ = _closest_xy(zx, zy, g.hull())
    return qx, qy, "both", g


def project_zmp(
    zmp,
    phase: str,
    stance,
    pose_R,
    pose_L,
    length: float,
    width: float,
    margin: float = 0.0,
    min_feet_distance: float = 1e-6,
):
    """Support-area projection of the commanded ZMP (paper §IV-B).

    phase "ssp": onto the stance foot (``stance`` "right"/"left"); "dsp": onto the
    reduced hull between (R) and (L), beyond them onto the nearer foot. Returns
    (zmp_s (2,), support) with support "both", "right" or "left" (who carries the
    weight). Poses (x, y, yaw) in m, m, rad; sizes in m.
    """
    zmp = vec2("zmp", zmp)
    pose_R, pose_L = pose3("pose_R", pose_R), pose3("pose_L", pose_L)
    a, b = _half_sizes(length, width, margin)
    qx, qy, support, _ = _project(float(zmp[0]), float(zmp[1]), phase, stance, pose_R, pose_L, a, b, min_feet_distance)
    return np.array([qx, qy]), support


@dataclass
class DistributionResult:
    """Output of ``ForceDistributor.distribute`` (world frame unless said otherwise).

    zmp: the projected ZMP P^s_ZMP (2,) m; projected: whether it moved (> 1e-12 m);
    support: "both", "right" or "left"; fz: (F_z,R, F_z,L) N;
    cop_R, cop_L: (2,) m (a foot without load gets its sole centre);
    force_R, force_L: (3,) N, world frame;
    mu_R, mu_L: (6,) [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] in each sole frame (N, m, N·m);
    loaded_R, loaded_L: whether the foot is meant to carry load (F_z > 0);
    degenerate: the feet were closer than ``min_feet_distance`` in DSP (handled as SSP).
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
    degenerate: bool = False


def _mu_in_sole(fx: float, fy: float, fz: float, cx: float, cy: float, pose) -> np.ndarray:
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = cx - x, cy - y
    return np.array([c * fx + s * fy, -s * fx + c * fy, fz, c * dx + s * dy, -s * dx + c * dy, 0.0])


def _listed(v):
    """An array as a list of Python floats (``checks.floats`` then reads it fastest)."""
    return v.tolist() if type(v) is np.ndarray else v


class ForceDistributor:
    """Projection + ankle-torque-minimizing split + per-foot targets (module docstring)."""

    def __init__(self, config: DistributionConfig | None = None):
        self.config = config or DistributionConfig()
        c = self.config
        self.omega2 = c.gravity / c.com_height
        self._a, self._b = _half_sizes(c.foot_length, c.foot_width, c.margin)

    def net_force(self, com, zmp) -> np.ndarray:
        """F = M (ω²(c − z), g) (3,) N, the LIPM ground reaction for COM c and ZMP z (m)."""
        c = self.config
        return c.mass * np.array([*(self.omega2 * (vec2("com", com) - vec2("zmp", zmp))), c.gravity])

    def distribute(self, zmp_cmd, com, phase: str, stance, pose_R, pose_L) -> DistributionResult:
        """zmp_cmd, com: world 2-vectors (m); phase "dsp"/"ssp"; stance "right"/"left"
        (used in SSP); pose_R, pose_L: (x, y, yaw) of the sole centres (m, m, rad)."""
        c = self.config
        zx, zy = floats("zmp_cmd", _listed(zmp_cmd), 2, "a 2-vector (x, y) in m")
        cx, cy = floats("com", _listed(com), 2, "a 2-vector (x, y) in m")
        pR = floats("pose_R", _listed(pose_R), 3, "a foot pose (x, y, yaw) in m, m, rad")
        pL = floats("pose_L", _listed(pose_L), 3, "a foot pose (x, y, yaw) in m, m, rad")
        degenerate = phase == "dsp" and math.hypot(pL[0] - pR[0], pL[1] - pR[1]) < c.min_feet_distance
        if degenerate:  # no feet line to split along: everything on the stance foot
            phase = "ssp"
        qx, qy, support, g = _project(zx, zy, phase, stance, pR, pL, self._a, self._b, c.min_feet_distance)
        total = c.mass * c.gravity
        Fx, Fy = c.mass * self.omega2 * (cx - qx), c.mass * self.omega2 * (cy - qy)
        if support == "right":
            fz_R, fz_L, cop_R, cop_L = total, 0.0, (qx, qy), (pL[0], pL[1])
        elif support == "left":
            fz_R, fz_L, cop_R, cop_L = 0.0, total, (pR[0], pR[1]), (qx, qy)
        else:
            fz_R, fz_L, cop_R, cop_L = self._bounded_split(qx, qy, g, total)
        rR, rL = fz_R / total, fz_L / total
        force_R = np.array([rR * Fx, rR * Fy, fz_R])
        force_L = np.array([rL * Fx, rL * Fy, fz_L])
        return DistributionResult(
            zmp=np.array([qx, qy]),
            projected=math.hypot(qx - zx, qy - zy) > 1e-12,
            support=support,
            fz=np.array([fz_R, fz_L]),
            cop_R=np.array(cop_R),
            cop_L=np.array(cop_L),
            force_R=force_R,
            force_L=force_L,
            mu_R=_mu_in_sole(rR * Fx, rR * Fy, fz_R, cop_R[0], cop_R[1], pR),
            mu_L=_mu_in_sole(rL * Fx, rL * Fy, fz_L, cop_L[0], cop_L[1], pL),
            loaded_R=fz_R > 0.0,
            loaded_L=fz_L > 0.0,
            degenerate=degenerate,
        )

    @staticmethod
    def _bounded_split(qx: float, qy: float, g: _Geometry, total: float):
        """Equal-moment split with each CoP kept on its segment [P1_i P2_i]."""
        t, h = g.t_h(qx, qy)
        t = min(1.0, max(0.0, t))
        fz_L = total * t
        fz_R = total - fz_L
        M = total * h  # total moment about the feet line, N·m
        m_lo = max(-fz_R * g.hR, M - fz_L * g.hL)
        m_hi = min(fz_R * g.hR, M + fz_L * g.hL)
        m_R = min(max(0.5 * M, m_lo), m_hi) if m_lo <= m_hi else 0.5 * (m_lo + m_hi)
        m_L = M - m_R
        a_R = m_R / fz_R if fz_R > 1e-9 * total else 0.0
        a_L = m_L / fz_L if fz_L > 1e-9 * total else 0.0
        return (fz_R, fz_L, (g.rx + a_R * g.nx, g.ry + a_R * g.ny), (g.lx + a_L * g.nx, g.ly + a_L * g.ny))
