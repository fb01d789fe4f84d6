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
- ``dsp_geometry``, ``half_sizes``, ``project_floats``: the float core the force
  distributor runs every tick (compiled: ``walking_control.support_kernels``).
"""

from __future__ import annotations

import math

import numpy as np

from sole_fem.checks import pose3, vec2
from sole_fem.gait import PHASES, SIDES
from sole_fem.geometry import rot_z
from walking_control.support_kernels import GEO, SUPPORT, closest_xy, project
from walking_control.support_kernels import dsp_geometry as dsp_geometry_kernel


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


def closest_point_in_polygon(p, poly) -> np.ndarray:
    """The point of the convex polygon ``poly`` (k, 2) closest to p: p itself when
    inside (boundary included), else the nearest point of the boundary."""
    p = vec2("point", p)
    poly = _ccw(np.asarray(poly, dtype=float))
    qx, qy, _ = closest_xy(float(p[0]), float(p[1]), np.ascontiguousarray(poly))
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


def dsp_geometry(pose_R, pose_L, a: float, b: float, min_dist: float) -> np.ndarray:
    """The DSP geometry of two feet poses (x, y, yaw) (``support_kernels.GEO``, (11,));
    ``ValueError`` if the sole centres are closer than min_dist (m)."""
    g = np.empty(len(GEO))
    dist = dsp_geometry_kernel(np.asarray(pose_R, dtype=float), np.asarray(pose_L, dtype=float), a, b, g)
    if not dist >= min_dist:
        raise ValueError(f"the sole centres are {dist:.3f} m apart: double support needs at least {min_dist} m")
    return g


def half_sizes(length: float, width: float, margin: float) -> tuple:
    a, b = length / 2.0 - margin, width / 2.0 - margin
    if a <= 0 or b <= 0:
        raise ValueError(f"margin {margin} m leaves no support area on a {length} x {width} m foot")
    return a, b


def perpendicular_segments(pose_R, pose_L, length, width, margin, min_dist=1e-6):
    a, b = half_sizes(length, width, margin)
    rx, ry, lx, ly, _, _, nx, ny, _, hR, hL = dsp_geometry(pose_R, pose_L, a, b, min_dist).tolist()
    n = np.array([nx, ny])
    p_R, p_L = np.array([rx, ry]), np.array([lx, ly])
    return (p_R - hR * n, p_R + hR * n), (p_L - hL * n, p_L + hL * n)


def reduced_support_hull(pose_R, pose_L, length: float, width: float, margin: float = 0.0) -> np.ndarray:
    """(4, 2) CCW polygon P1_R P2_R P2_L P1_L (world, m): the DSP region of the ZMP for
    which each CoP can stay on its perpendicular (R)/(L) inside its foot."""
    pose_R, pose_L = pose3("pose_R", pose_R), pose3("pose_L", pose_L)
    seg_R, seg_L = perpendicular_segments(pose_R, pose_L, length, width, margin)
    return _ccw(np.array([seg_R[0], seg_R[1], seg_L[1], seg_L[0]]))


def project_floats(zx, zy, phase, stance, pose_R, pose_L, a, b, min_dist):
    """Float core of ``project_zmp`` (poses (x, y, yaw), half-sizes a, b; the kernel
    ``support_kernels.project``): (qx, qy, support, DSP geometry ``GEO`` or None)."""
    ssp = phase == "ssp"
    if ssp:
        if stance not in SIDES:
            raise ValueError(f"in SSP the stance foot must be one of {SIDES}, got {stance!r}")
    elif phase != "dsp":
        raise ValueError(f"phase must be one of {PHASES}, got {phase!r}")
    g = np.empty(len(GEO))
    pR, pL = np.asarray(pose_R, dtype=float), np.asarray(pose_L, dtype=float)
    qx, qy, code = project(zx, zy, ssp, stance == "right", pR, pL, a, b, min_dist, g)
    if code < 0:
        dsp_geometry(pR, pL, a, b, min_dist)  # raises: the feet are too close
    return qx, qy, SUPPORT[code], None if ssp else g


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
