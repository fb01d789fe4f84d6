"""Compiled kernels of the ZMP's support areas (``walking_control.support_area``);
numba, ``walking_control.jit``.

A foot is the rectangle of half-sizes a × b at its sole centre (x, y, yaw). The double
support geometry of two feet is one array ``g`` laid out by ``GEO``: the sole centres
(rx, ry), (lx, ly), the unit feet line u = (ux, uy) from right to left, its left normal
n = (nx, ny), the centres' distance and the half-chords hR, hL of each foot along n (the
perpendiculars (R) and (L) of ``docs/controller.md`` §3).

- ``rect_verts``: a foot's CCW corners; ``closest_xy``: the closest point of a convex
  CCW polygon; ``rect_chord``: a rectangle's half-chord through its centre;
- ``dsp_geometry`` fills ``g``; ``t_h``: a point's position along R→L and its offset
  from the feet line; ``dsp_hull``: the reduced hull P1_R P2_R P2_L P1_L;
- ``project``: the support-area projection of the ZMP (SSP: onto the stance foot; DSP:
  onto the reduced hull between (R) and (L), beyond them onto the nearer foot).
"""

from __future__ import annotations

import math

import numpy as np

from walking_control.jit import compiled

__all__ = ["GEO", "SUPPORT", "rect_verts", "closest_xy", "rect_chord", "dsp_geometry", "t_h", "dsp_hull", "project"]

#: slots of the DSP geometry array g
GEO = ("rx", "ry", "lx", "ly", "ux", "uy", "nx", "ny", "dist", "hR", "hL")
#: support codes of ``project``: who carries the weight
SUPPORT = ("both", "right", "left")


def _rect_verts(cx, cy, yaw, a, b, out) -> None:
    """out (4, 2): CCW corners of the half-sizes a × b rectangle at (cx, cy), rotated by yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    for i in range(4):
        x = -a if i == 0 or i == 3 else a
        y = -b if i < 2 else b
        out[i, 0] = cx + c * x - s * y
        out[i, 1] = cy + s * x + c * y


def _closest_xy(px, py, verts):
    """Closest point of the convex CCW polygon verts (n, 2) to (px, py): (qx, qy, inside)."""
    n = verts.shape[0]
    inside = True
    for i in range(n):
        ax, ay = verts[i, 0], verts[i, 1]
        bx, by = verts[(i + 1) % n, 0], verts[(i + 1) % n, 1]
        if (bx - ax) * (py - ay) - (by - ay) * (px - ax) < 0.0:
            inside = False
            break
    if inside:
        return px, py, True
    best_x, best_y = px, py
    best_d = math.inf
    for i in range(n):
        ax, ay = verts[i, 0], verts[i, 1]
        bx, by = verts[(i + 1) % n, 0], verts[(i + 1) % n, 1]
        ex, ey = bx - ax, by - ay
        L2 = ex * ex + ey * ey
        s = 0.0 if L2 == 0.0 else min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / L2))
        qx, qy = ax + s * ex, ay + s * ey
        d = (qx - px) * (qx - px) + (qy - py) * (qy - py)
        if d < best_d:
            best_x, best_y, best_d = qx, qy, d
    return best_x, best_y, False


def _rect_chord(yaw, nx, ny, a, b) -> float:
    """Half-length of the chord through the centre of a rectangle (half-sizes a, b,
    rotated by yaw) along the unit direction (nx, ny)."""
    c, s = math.cos(yaw), math.sin(yaw)
    lx, ly = abs(c * nx + s * ny), abs(-s * nx + c * ny)
    return min(a / lx if lx > 1e-15 else math.inf, b / ly if ly > 1e-15 else math.inf)


def _dsp_geometry(pR, pL, a, b, g) -> float:
    """Fill g (``GEO``) for the feet poses pR, pL (x, y, yaw); returns the centres'
    distance (g is complete only if it is > 0)."""
    rx, ry, yaw_R = pR[0], pR[1], pR[2]
    lx, ly, yaw_L = pL[0], pL[1], pL[2]
    dx, dy = lx - rx, ly - ry
    dist = math.hypot(dx, dy)
    g[0], g[1], g[2], g[3], g[8] = rx, ry, lx, ly, dist
    if not dist > 0.0:
        return dist
    ux, uy = dx / dist, dy / dist
    nx, ny = -uy, ux
    g[4], g[5], g[6], g[7] = ux, uy, nx, ny
    g[9] = rect_chord(yaw_R, nx, ny, a, b)
    g[10] = rect_chord(yaw_L, nx, ny, a, b)
    return dist


def _t_h(g, zx, zy):
    """(t, h): the point's position along R→L (0 at P_R, 1 at P_L) and its offset (m)."""
    rx, ry = zx - g[0], zy - g[1]
    return (rx * g[4] + ry * g[5]) / g[8], rx * g[6] + ry * g[7]


def _dsp_hull(g, out) -> None:
    """out (4, 2): P_R + h_R n, P_R − h_R n, P_L − h_L n, P_L + h_L n (CCW: n is u turned left)."""
    rx, ry, lx, ly, nx, ny, hR, hL = g[0], g[1], g[2], g[3], g[6], g[7], g[9], g[10]
    out[0, 0], out[0, 1] = rx + hR * nx, ry + hR * ny
    out[1, 0], out[1, 1] = rx - hR * nx, ry - hR * ny
    out[2, 0], out[2, 1] = lx - hL * nx, ly - hL * ny
    out[3, 0], out[3, 1] = lx + hL * nx, ly + hL * ny


def _project(zx, zy, ssp, stance_right, pR, pL, a, b, min_dist, g):
    """(qx, qy, support) of the ZMP (zx, zy) (``SUPPORT`` index; −1 if in DSP the sole
    centres are closer than min_dist). In DSP g receives the geometry (``dsp_geometry``)."""
    verts = np.empty((4, 2))
    if ssp:
        p = pR if stance_right else pL
        rect_verts(p[0], p[1], p[2], a, b, verts)
        qx, qy, _ = closest_xy(zx, zy, verts)
        return qx, qy, 1 if stance_right else 2
    if not dsp_geometry(pR, pL, a, b, g) >= min_dist:
        return zx, zy, -1
    t, _ = t_h(g, zx, zy)
    if t < 0.0:
        rect_verts(pR[0], pR[1], pR[2], a, b, verts)
        qx, qy, _ = closest_xy(zx, zy, verts)
        return qx, qy, 1
    if t > 1.0:
        rect_verts(pL[0], pL[1], pL[2], a, b, verts)
        qx, qy, _ = closest_xy(zx, zy, verts)
        return qx, qy, 2
    dsp_hull(g, verts)
    qx, qy, _ = closest_xy(zx, zy, verts)
    return qx, qy, 0


rect_verts = compiled(_rect_verts)
closest_xy = compiled(_closest_xy)
rect_chord = compiled(_rect_chord)
dsp_geometry = compiled(_dsp_geometry)
t_h = compiled(_t_h)
dsp_hull = compiled(_dsp_hull)
project = compiled(_project)
