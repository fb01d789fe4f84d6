"""Support areas of the ZMP (paper §IV-B, ``docs/controller.md`` §3): the feet polygons,
the reduced double-support hull and the projection of the commanded ZMP onto them.

All points are world-frame 2-vectors on the ground plane (m); foot poses are (x, y, yaw)
of the sole centre (m, m, rad); a foot is a length × width rectangle, shrunk by
``margin`` on every side.

- SSP: the ZMP goes to the closest point of the stance-foot polygon.
- DSP: between the perpendiculars (R) and (L) to the feet line at each foot
  (0 ≤ t ≤ 1) the ZMP goes to the closest point of the reduced convex hull
  P1_R P2_R P2_L P1_L ([P1_i P2_i] = (i) ∩ foot polygon i); beyond (R) or (L) it goes
  to the closest point of that foot's polygon, which then carries all the weight.

Public API
----------
- ``foot_polygon(center, yaw, length, width, margin=0) -> (4, 2)`` CCW corners
- ``closest_point_in_polygon(p, poly) -> (2,)`` (p itself when inside)
- ``line_segment_in_polygon(point, direction, poly) -> (P1, P2)``
- ``reduced_support_hull(pose_R, pose_L, length, width, margin=0) -> (4, 2)``
- ``project_zmp(zmp, phase, stance, pose_R, pose_L, length, width, margin=0)
  -> (zmp_s, support)`` with support in {"both", "right", "left"}
- ``DspGeometry``, ``half_sizes``, ``project_floats``: the float core the force
  distributor runs every tick.
"""

from __future__ import annotations

import math

import numpy as np

from sole_fem.checks import pose3, vec2
from sole_fem.gait import PHASES, SIDES
from sole_fem.geometry import rot_z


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


class DspGeometry:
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


def half_sizes(length: float, width: float, margin: float) -> tuple:
    a, b = length / 2.0 - margin, width / 2.0 - margin
    if a <= 0 or b <= 0:
        raise ValueError(f"margin {margin} m leaves no support area on a {length} x {width} m foot")
    return a, b


def perpendicular_segments(pose_R, pose_L, length, width, margin, min_dist=1e-6):
    a, b = half_sizes(length, width, margin)
    g = DspGeometry(tuple(map(float, pose_R)), tuple(map(float, pose_L)), a, b, min_dist)
    n = np.array([g.nx, g.ny])
    p_R, p_L = np.array([g.rx, g.ry]), np.array([g.lx, g.ly])
    return (p_R - g.hR * n, p_R + g.hR * n), (p_L - g.hL * n, p_L + g.hL * n)


def reduced_support_hull(pose_R, pose_L, length: float, width: float, margin: float = 0.0) -> np.ndarray:
    """(4, 2) CCW polygon P1_R P2_R P2_L P1_L (world, m): the DSP region of the ZMP for
    which each CoP can stay on its perpendicular (R)/(L) inside its foot."""
    pose_R, pose_L = pose3("pose_R", pose_R), pose3("pose_L", pose_L)
    seg_R, seg_L = perpendicular_segments(pose_R, pose_L, length, width, margin)
    return _ccw(np.array([seg_R[0], seg_R[1], seg_L[1], seg_L[0]]))


def project_floats(zx, zy, phase, stance, pose_R, pose_L, a, b, min_dist):
    """Float core of ``project_zmp`` (poses as float tuples, half-sizes a, b): (qx, qy, support, geometry or None)."""
    if phase == "ssp":
        if stance not in SIDES:
            raise ValueError(f"in SSP the stance foot must be one of {SIDES}, got {stance!r}")
        x, y, yaw = pose_R if stance == "right" else pose_L
        qx, qy, _ = _closest_xy(zx, zy, _rect_verts(x, y, yaw, a, b))
        return qx, qy, stance, None
    if phase != "dsp":
        raise ValueError(f"phase must be one of {PHASES}, got {phase!r}")
    g = DspGeometry(pose_R, pose_L, a, b, min_dist)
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
    a, b = half_sizes(length, width, margin)
    qx, qy, support, _ = project_floats(
        float(zmp[0]), float(zmp[1]), phase, stance, pose_R, pose_L, a, b, min_feet_distance
    )
    return np.array([qx, qy]), support
