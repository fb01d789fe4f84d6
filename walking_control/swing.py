"""Swing-foot and transfer profiles of the walking pattern.

ZMP transfers and the horizontal swing motion use the quintic s(τ) = 10τ³ − 15τ⁴ + 6τ⁵
(zero velocity and acceleration at both ends); the swing height is
h · 64 τ³ (1 − τ)³ (peak h at mid-swing, zero velocity and acceleration at lift-off and
touch-down); the yaw follows s(τ) along the shortest angle. ``quintic`` and ``bump`` are compiled
(numba, ``walking_control.jit``): the online pattern's kernels evaluate them.
"""

from __future__ import annotations

import numpy as np

from walking_control.jit import compiled
from walking_control.reach import wrap_angle

__all__ = ["quintic", "bump", "swing_trajectory"]


def _quintic(tau: float):
    """s, ds/dτ, d²s/dτ² of 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1] (clamped outside)."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2 = tau * tau
    return (
        t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2),
        30.0 * t2 * (1.0 - tau) ** 2,
        60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau),
    )


quintic = compiled(_quintic)


def _bump(tau: float):
    """b, db/dτ, d²b/dτ² of 64 τ³ (1 − τ)³ (0 at both ends, 1 at τ = 1/2)."""
    if tau <= 0.0 or tau >= 1.0:
        return 0.0, 0.0, 0.0
    u = 1.0 - tau
    # compiled and interpreted alike, bit for bit: a cube through pow() (a float exponent:
    # an integer one compiles to products), a square as a product (LLVM makes pow(x, 2.0)
    # one, libm's pow differs from it in the last bit at times)
    return (
        64.0 * tau**3.0 * u**3.0,
        192.0 * (tau * tau) * (u * u) * (u - tau),
        384.0 * tau * u * (u * u - 3.0 * tau * u + tau * tau),
    )


bump = compiled(_bump)


def swing_trajectory(start, end, height: float, duration: float, t: float):
    """Swing-foot pose (x, y, z, yaw), velocity and acceleration (4,) at time t (s)
    since lift-off; start/end: (x, y, yaw) on the ground (m, m, rad); height (m)."""
    tau = t / duration
    s, ds, dds = quintic(tau)
    b, db, ddb = bump(tau)
    d = np.array([end[0] - start[0], end[1] - start[1], 0.0, wrap_angle(end[2] - start[2])])
    p0 = np.array([start[0], start[1], 0.0, start[2]])
    pos = p0 + s * d
    vel = ds / duration * d
    acc = dds / duration**2 * d
    pos[2] = height * b
    vel[2] = height * db / duration
    acc[2] = height * ddb / duration**2
    return pos, vel, acc
