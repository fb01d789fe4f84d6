"""Compiled kernel of the feet targets (``walking_control.command_world.foot_target``);
numba, ``walking_control.jit``.

``foot_pose``: the sole-frame target of a foot reference (x, y, z, yaw) composed with a
sole-frame offset δ = [p, θ]: R_W = R_z(yaw) exp(θ), p_W = p_ref + R_z(yaw) p, written
as the (3, 4) matrix [R_W | p_W]. exp(θ) is Rodrigues' formula as Pinocchio's ``exp3``
evaluates it (its series below |θ| = ε^(1/4), ε the float64 epsilon), so the result
equals ``SE3(R_z, p_ref) * SE3(exp3(θ), p)`` to rounding.
"""

from __future__ import annotations

import math

from walking_control.jit import compiled

__all__ = ["foot_pose"]

_EPS = 2.220446049250313e-16  # float64 epsilon
_PREC3 = _EPS**0.25  # where exp3's Taylor series takes over


def _foot_pose(foot, off, out) -> None:
    """out (3, 4) = [R_z(foot[3]) exp(off[3:6]) | foot[0:3] + R_z(foot[3]) off[0:3]]."""
    v0, v1, v2 = off[3], off[4], off[5]
    t2 = v0 * v0 + v1 * v1 + v2 * v2 + _EPS * _EPS
    t = math.sqrt(t2)
    if t > _PREC3:
        ct = math.cos(t)
        a2 = (1.0 - ct) / t2
        a1 = math.sin(t) / t
    else:
        a2 = 0.5 - t2 / 24.0
        a1 = 1.0 - t2 / 6.0
        ct = 1.0 - t2 / 2.0
    E00 = a2 * v0 * v0 + ct
    E01 = a2 * v0 * v1 - a1 * v2
    E02 = a2 * v0 * v2 + a1 * v1
    E10 = a2 * v1 * v0 + a1 * v2
    E11 = a2 * v1 * v1 + ct
    E12 = a2 * v1 * v2 - a1 * v0
    E20 = a2 * v2 * v0 - a1 * v1
    E21 = a2 * v2 * v1 + a1 * v0
    E22 = a2 * v2 * v2 + ct
    c, s = math.cos(foot[3]), math.sin(foot[3])
    out[0, 0] = c * E00 - s * E10
    out[0, 1] = c * E01 - s * E11
    out[0, 2] = c * E02 - s * E12
    out[1, 0] = s * E00 + c * E10
    out[1, 1] = s * E01 + c * E11
    out[1, 2] = s * E02 + c * E12
    out[2, 0] = E20
    out[2, 1] = E21
    out[2, 2] = E22
    out[0, 3] = foot[0] + (c * off[0] - s * off[1])
    out[1, 3] = foot[1] + (s * off[0] + c * off[1])
    out[2, 3] = foot[2] + off[2]


foot_pose = compiled(_foot_pose)
