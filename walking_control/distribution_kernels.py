"""Compiled kernel of the ZMP-force distribution (``walking_control.distribution``);
numba, ``walking_control.jit``.

``distribute`` is one tick of ``ForceDistributor.distribute``: the support-area
projection (``walking_control.support_kernels.project``), the LIPM net force, the
ankle-torque-minimizing split with each CoP kept on its foot's perpendicular
(``bounded_split``) and the per-foot targets μ in the sole frames (``mu_in_sole``),
written into one row laid out by ``SLOTS``. The formulas are those of the
distribution's module docstring (``docs/controller.md`` §3). ``distribute_feet`` is the
same with the feet given by their references (x, y, z, yaw); ``distribute_feet_top``
also moves the μ to the top face (``top_face``), in the same call.

``top_face`` moves both feet's μ from the ground plane (the distribution's CoPs) to the
foam's top face, where ``SoleModel`` and the admittance define μ.
"""

from __future__ import annotations

import math

import numpy as np

from walking_control.jit import compiled
from walking_control.support_kernels import project, t_h

__all__ = [
    "SLOTS",
    "ROW",
    "bounded_split",
    "mu_in_sole",
    "distribute",
    "distribute_feet",
    "distribute_feet_top",
    "top_face",
]

#: name -> (start, stop) in the row ``distribute`` writes
SLOTS = {
    "zmp": (0, 2),
    "fz": (2, 4),
    "cop_R": (4, 6),
    "cop_L": (6, 8),
    "force_R": (8, 11),
    "force_L": (11, 14),
    "mu_R": (14, 20),
    "mu_L": (20, 26),
    "projected": (26, 27),
    "degenerate": (27, 28),
}
ROW = 28


def _bounded_split(qx, qy, g, total):
    """Equal-moment split of the ZMP (qx, qy) and the force total (N) between the feet
    of the DSP geometry g (``support_kernels.GEO``), each CoP kept on its segment
    [P1_i P2_i]: (fz_R, fz_L, cop_R x, y, cop_L x, y)."""
    t, h = t_h(g, qx, qy)
    t = min(1.0, max(0.0, t))
    fz_L = total * t
    fz_R = total - fz_L
    hR, hL = g[9], g[10]
    M = total * h  # total moment about the feet line, N·m
    m_lo = max(-fz_R * hR, M - fz_L * hL)
    m_hi = min(fz_R * hR, M + fz_L * hL)
    m_R = min(max(0.5 * M, m_lo), m_hi) if m_lo <= m_hi else 0.5 * (m_lo + m_hi)
    m_L = M - m_R
    a_R = m_R / fz_R if fz_R > 1e-9 * total else 0.0
    a_L = m_L / fz_L if fz_L > 1e-9 * total else 0.0
    nx, ny = g[6], g[7]
    return fz_R, fz_L, g[0] + a_R * nx, g[1] + a_R * ny, g[2] + a_L * nx, g[3] + a_L * ny


def _mu_in_sole(fx, fy, fz, cx, cy, pose, out) -> None:
    """out (6,) = μ in the sole frame of the world force (fx, fy, fz) at the world CoP
    (cx, cy), for the sole centre pose (x, y, yaw)."""
    x, y, yaw = pose[0], pose[1], pose[2]
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = cx - x, cy - y
    out[0] = c * fx + s * fy
    out[1] = -s * fx + c * fy
    out[2] = fz
    out[3] = c * dx + s * dy
    out[4] = -s * dx + c * dy
    out[5] = 0.0


def _distribute(zmp, com, ssp, stance, pR, pL, a, b, min_dist, mass, omega2, gravity, g, out) -> int:
    """One distribution (module docstring) into out (``SLOTS``): ZMP command zmp (2,),
    COM com (2,), SSP or DSP, stance 0 (right), 1 (left) or −1 (unknown), feet poses pR,
    pL (x, y, yaw), foot half-sizes a, b, min_dist: the DSP feet distance below which all
    goes on the stance foot (``degenerate``); g: workspace of the DSP geometry.
    Returns the support (``support_kernels.SUPPORT`` index), −2 if the stance foot is
    needed and unknown, −3 if an input is not finite (nothing written)."""
    for k in range(3):
        if not (math.isfinite(pR[k]) and math.isfinite(pL[k]) and math.isfinite(zmp[k % 2] + com[k % 2])):
            return -3
    zx, zy, cx, cy = zmp[0], zmp[1], com[0], com[1]
    degenerate = not ssp and math.hypot(pL[0] - pR[0], pL[1] - pR[1]) < min_dist
    if ssp or degenerate:
        if stance < 0:
            return -2
        ssp = True
    qx, qy, support = project(zx, zy, ssp, stance == 0, pR, pL, a, b, min_dist, g)
    total = mass * gravity
    Fx, Fy = mass * omega2 * (cx - qx), mass * omega2 * (cy - qy)
    if support == 1:
        fz_R, fz_L, cRx, cRy, cLx, cLy = total, 0.0, qx, qy, pL[0], pL[1]
    elif support == 2:
        fz_R, fz_L, cRx, cRy, cLx, cLy = 0.0, total, pR[0], pR[1], qx, qy
    else:
        fz_R, fz_L, cRx, cRy, cLx, cLy = bounded_split(qx, qy, g, total)
    rR, rL = fz_R / total, fz_L / total
    out[0], out[1] = qx, qy
    out[2], out[3] = fz_R, fz_L
    out[4], out[5], out[6], out[7] = cRx, cRy, cLx, cLy
    out[8], out[9], out[10] = rR * Fx, rR * Fy, fz_R
    out[11], out[12], out[13] = rL * Fx, rL * Fy, fz_L
    mu_in_sole(rR * Fx, rR * Fy, fz_R, cRx, cRy, pR, out[14:20])
    mu_in_sole(rL * Fx, rL * Fy, fz_L, cLx, cLy, pL, out[20:26])
    out[26] = 1.0 if math.hypot(qx - zx, qy - zy) > 1e-12 else 0.0
    out[27] = 1.0 if degenerate else 0.0
    return support


def _distribute_feet(zmp, com, ssp, stance, fR, fL, a, b, min_dist, mass, omega2, gravity, g, out) -> int:
    """``distribute`` with the feet given as references (x, y, z, yaw): the poses are
    their (x, y, yaw)."""
    pR, pL = np.empty(3), np.empty(3)
    pR[0], pR[1], pR[2] = fR[0], fR[1], fR[3]
    pL[0], pL[1], pL[2] = fL[0], fL[1], fL[3]
    return distribute(zmp, com, ssp, stance, pR, pL, a, b, min_dist, mass, omega2, gravity, g, out)


bounded_split = compiled(_bounded_split)
mu_in_sole = compiled(_mu_in_sole)
distribute = compiled(_distribute)
distribute_feet = compiled(_distribute_feet)


def _top_face(mu_R, mu_L, h, out) -> None:
    """out (2, 6) = μ_R, μ_L with their CoPs moved from the ground plane up to the foam's
    top face, h (m) above it: x_top = x_g + h F_x/F_z, y_top = y_g + h F_y/F_z (a foot
    with F_z ≤ 1e-9 N keeps its CoP)."""
    for i in range(2):
        mu = mu_R if i == 0 else mu_L
        for k in range(6):
            out[i, k] = mu[k]
        f2 = mu[2]
        if f2 > 1e-9:
            out[i, 3] = mu[3] + h * mu[0] / f2
            out[i, 4] = mu[4] + h * mu[1] / f2


top_face = compiled(_top_face)


def _distribute_feet_top(zmp, com, ssp, stance, fR, fL, consts, g, out, top) -> int:
    """``distribute_feet`` into out, then ``top_face`` of its μ_R, μ_L into top (2, 6) (if
    the distribution succeeded); consts: a, b, min_dist, mass, omega2, gravity, h (the
    foam's thickness, m)."""
    support = distribute_feet(
        zmp, com, ssp, stance, fR, fL, consts[0], consts[1], consts[2], consts[3], consts[4], consts[5], g, out
    )
    if support >= 0:
        top_face(out[14:20], out[20:26], consts[6], top)
    return support


distribute_feet_top = compiled(_distribute_feet_top)
