"""Compiled kernels of rigid poses: the feet targets
(``walking_control.command_world.foot_target``) and the logarithms of the whole-body
QP's task errors (``walking_control.wbc_kernels.task_errors``); numba,
``walking_control.jit``.

``foot_pose``: the sole-frame target of a foot reference (x, y, z, yaw) composed with a
sole-frame offset δ = [p, θ]: R_W = R_z(yaw) exp(θ), p_W = p_ref + R_z(yaw) p, written
as the (3, 4) matrix [R_W | p_W]. exp(θ) is Rodrigues' formula as Pinocchio's ``exp3``
evaluates it (its series below |θ| = ε^(1/4), ε the float64 epsilon), so the result
equals ``SE3(R_z, p_ref) * SE3(exp3(θ), p)`` to rounding.

``compose``: the product X_a X_b of two poses given as (4, 4) homogeneous matrices
(R_a R_b, R_a p_b + p_a), as ``pinocchio.SE3.__mul__`` evaluates it.

``feet_targets``: both feet's ``foot_pose`` as (4, 4) matrices in one call, each
left-multiplied (``compose``) by its command-world offset H_i when asked.

``log3`` / ``log6``: the rotation vector of R and the twist of (R, p), evaluated as
Pinocchio's ``log3`` / ``log6`` do (R's columns renormalized; θ = arccos((tr R − 1)/2),
its series near 0 below ε^(1/3)) for rotations up to θ = π/2, where they agree with
Pinocchio to rounding. Beyond (arccos is ill-conditioned towards π, and the rotation
by π needs its own branch) they return False and write nothing: the caller then asks
Pinocchio.
"""

from __future__ import annotations

import math

import numpy as np

from walking_control.jit import compiled

__all__ = ["foot_pose", "compose", "feet_targets", "log3", "log6"]

_EPS = 2.220446049250313e-16  # float64 epsilon
_PREC3 = _EPS**0.25  # where exp3's Taylor series takes over
_PREC2 = _EPS ** (1.0 / 3.0)  # where log3's and log6's series take over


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


def _compose(Xa, Xb, out) -> None:
    """out (4, 4) = Xa Xb of two rigid poses (4, 4): [R_a R_b | R_a p_b + p_a; 0 0 0 1]."""
    for i in range(3):
        a0, a1, a2 = Xa[i, 0], Xa[i, 1], Xa[i, 2]
        for j in range(4):
            out[i, j] = a0 * Xb[0, j] + a1 * Xb[1, j] + a2 * Xb[2, j]
        out[i, 3] += Xa[i, 3]
    out[3, 0] = out[3, 1] = out[3, 2] = 0.0
    out[3, 3] = 1.0


def _log3(R, out):
    """(ok, θ): out = log3(R) (module docstring); ok False (nothing written) beyond θ = π/2."""
    n0 = math.sqrt(R[0, 0] * R[0, 0] + R[1, 0] * R[1, 0] + R[2, 0] * R[2, 0])
    n1 = math.sqrt(R[0, 1] * R[0, 1] + R[1, 1] * R[1, 1] + R[2, 1] * R[2, 1])
    a0, a1, a2 = R[0, 0] / n0, R[1, 0] / n0, R[2, 0] / n0
    b0, b1, b2 = R[0, 1] / n1, R[1, 1] / n1, R[2, 1] / n1
    c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    a0, a1, a2 = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0
    tr = a0 + b1 + c2
    cos_t = (tr - 1.0) / 2.0
    if not cos_t >= 0.0:  # beyond π/2 (or not finite): Pinocchio's
        return False, math.pi
    if tr <= 3.0 - _PREC2:
        theta = math.acos(cos_t)
    else:
        theta = math.sqrt(2.0 * (1.0 - cos_t) + _EPS * _EPS)
    w0, w1, w2 = 0.5 * (b2 - c1), 0.5 * (c0 - a2), 0.5 * (a1 - b0)
    n2 = w0 * w0 + w1 * w1 + w2 * w2
    t = theta / math.sin(theta) if theta >= _PREC2 else 1.0 + n2 / 6.0 + n2 * n2 * 3.0 / 40.0
    out[0] = t * w0
    out[1] = t * w1
    out[2] = t * w2
    return True, theta


def _log6(R, p, out) -> bool:
    """out (6,) = log6 of the pose (R, p): [linear, angular] (module docstring); False
    (nothing written) beyond a rotation by π/2."""
    u0, u1, u2 = 0.5 * (R[2, 1] - R[1, 2]), 0.5 * (R[0, 2] - R[2, 0]), 0.5 * (R[1, 0] - R[0, 1])
    t2 = u0 * u0 + u1 * u1 + u2 * u2
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    ok, theta = log3(R, out[3:6])
    if not ok:
        return False
    if tr >= 3.0 - _PREC2:
        alpha = 1.0 - t2 / 12.0 - t2 * t2 / 720.0
        beta = 1.0 / 12.0 + t2 / 720.0
    else:
        st, ct = math.sin(theta), math.cos(theta)
        alpha = theta * st / (2.0 * (1.0 - ct))
        beta = 1.0 / (theta * theta) - st / (2.0 * theta * (1.0 - ct))
    w0, w1, w2 = out[3], out[4], out[5]
    bd = beta * (w0 * p[0] + w1 * p[1] + w2 * p[2])
    out[0] = alpha * p[0] - 0.5 * (w1 * p[2] - w2 * p[1]) + bd * w0
    out[1] = alpha * p[1] - 0.5 * (w2 * p[0] - w0 * p[2]) + bd * w1
    out[2] = alpha * p[2] - 0.5 * (w0 * p[1] - w1 * p[0]) + bd * w2
    return True


def _feet_targets(foot_R, foot_L, off_R, off_L, H, mask, out) -> None:
    """out (2, 4, 4): foot i (0 right, 1 left) ``foot_pose`` of its reference (x, y, z,
    yaw) and sole offset as a homogeneous matrix, times H[i] (4, 4) on the left
    (``compose``) when bit i of mask is set."""
    tmp = np.empty((4, 4))
    for i in range(2):
        X = tmp if mask & (1 << i) else out[i]
        foot_pose(foot_R if i == 0 else foot_L, off_R if i == 0 else off_L, X[:3])
        X[3, 0] = X[3, 1] = X[3, 2] = 0.0
        X[3, 3] = 1.0
        if mask & (1 << i):
            compose(H[i], tmp, out[i])


foot_pose = compiled(_foot_pose)
compose = compiled(_compose)
feet_targets = compiled(_feet_targets)
log3 = compiled(_log3)
log6 = compiled(_log6)
