"""Compiled kernels of the online pattern's tick (``walking_control.online_wpg``; numba,
``walking_control.jit``): both axes of the cart-table preview law of
``walking_control.preview`` (Kajita et al., ICRA 2003), state x = [c, ċ, c̈] (3, 2).

``cart_step``: x_{k+1} = A x_k + B u_k, the jerk u_k (2,) held over the tick.
``preview_jerk``: the ZMP error e_k = e_{k−1} + C x_k − p^ref_k and the jerk
u_k = −G_i e_k − G_x x_k − Σ_{j=1}^{N} G_p[j−1] p^ref_{k+j}, the reference held at its
last sample beyond its end. ``preview_tick``: both, one tick on; ``preview_advance``:
the same tick written into the pattern's state array (its tick, nothing allocated
outside the kernel). ``sample_between``: the references at a time s after a tick: the
exact cubic of the held jerk and the ZMP reference of a transfer. ``swing_foot``: the
swing foot's pose and rate (``swing.quintic`` horizontally and in yaw, plus
``swing.bump`` in height).
"""

from __future__ import annotations

import numpy as np

from walking_control.jit import compiled
from walking_control.swing import bump, quintic

__all__ = ["cart_step", "preview_jerk", "preview_tick", "preview_advance", "sample_between", "swing_foot"]


def _cart_step(A, B, x, u):
    """A x + B uᵀ (3, 2): A (3, 3), B (3,), x (3, 2), u (2,)."""
    out = np.empty((3, 2))
    for r in range(3):
        for a in range(2):
            out[r, a] = (A[r, 0] * x[0, a] + A[r, 1] * x[1, a] + A[r, 2] * x[2, a]) + B[r] * u[a]
    return out


def _preview_jerk(x, err_before, C, ref, i, G_i, G_x, G_p):
    """(e_k (2,), u_k (2,)) at reference row i of ref (n, 2) (module docstring)."""
    n = ref.shape[0]
    err = np.empty(2)
    u = np.empty(2)
    for a in range(2):
        e = err_before[a] + ((C[0] * x[0, a] + C[1] * x[1, a] + C[2] * x[2, a]) - ref[i, a])
        s = 0.0
        for k in range(G_p.shape[0]):
            s += G_p[k] * ref[min(i + 1 + k, n - 1), a]
        err[a] = e
        u[a] = -G_i * e - (G_x[0] * x[0, a] + G_x[1] * x[1, a] + G_x[2] * x[2, a]) - s
    return err, u


def _preview_tick(A, B, x, u, err_before, C, ref, i, G_i, G_x, G_p):
    """(x_{k+1}, e_{k+1}, u_{k+1}): ``cart_step`` of (x, u), then ``preview_jerk`` at
    reference row i."""
    x1 = cart_step(A, B, x, u)
    err, u1 = preview_jerk(x1, err_before, C, ref, i, G_i, G_x, G_p)
    return x1, err, u1


def _preview_advance(law, state, ref, i, G_i, G_p) -> None:
    """``preview_tick`` in place on state (6, 2) = [x (3 rows), u, e_{k−1}, e_k] with
    law (6, 3) = [A (3 rows), B, C, G_x]: e_{k−1} ← e_k, then (x, e_k, u) ← (x_{k+1},
    e_{k+1}, u_{k+1}) of ``preview_tick(A, B, x, u, e_{k−1}, C, ref, i, G_i, G_x, G_p)``."""
    A, B, C, G_x = law[0:3], law[3], law[4], law[5]
    x, u, err_before, err = state[0:3], state[3], state[4], state[5]
    for a in range(2):
        err_before[a] = err[a]
    x1, e1, u1 = preview_tick(A, B, x, u, err_before, C, ref, i, G_i, G_x, G_p)
    for r in range(3):
        for a in range(2):
            x[r, a] = x1[r, a]
    for a in range(2):
        err[a] = e1[a]
        u[a] = u1[a]


def _sample_between(x, u, s, tau, ends, out):
    """The references s (s) after a tick of state x (3, 2) and held jerk u (2,), per axis:
    out[0:2] the COM c + s ċ + s²/2 c̈ + s³/6 u, out[2:4] its rate ċ + s c̈ + s²/2 u,
    out[4:6] its acceleration c̈ + s u (the exact cubic of the held jerk); out[6:8] the
    ZMP reference z0 + q (z1 − z0) of the transfer from z0 = ends[0:2] to z1 = ends[2:4],
    q = ``swing.quintic(tau)`` at the transfer's progress tau. Returns the ZMP (x, y)."""
    q = quintic(tau)[0]
    h2 = 0.5 * s * s
    h3 = s * s * s / 6.0
    for a in range(2):
        c, v, acc, j = x[0, a], x[1, a], x[2, a], u[a]
        out[a] = c + s * v + h2 * acc + h3 * j
        out[2 + a] = v + s * acc + h2 * j
        out[4 + a] = acc + s * j
        out[6 + a] = ends[a] + q * (ends[2 + a] - ends[a])
    return out[6], out[7]


cart_step = compiled(_cart_step)
preview_jerk = compiled(_preview_jerk)
preview_tick = compiled(_preview_tick)
preview_advance = compiled(_preview_advance)
sample_between = compiled(_sample_between)


def _swing_foot(tau, swing, out) -> None:
    """The swing foot at progress tau of its swing: out[0:4] its pose p0 + s(τ) d plus
    h b(τ) in height, out[4:8] its rate (s'(τ) d + h b'(τ) ẑ) / T; swing (10,): the start
    pose p0 (x, y, z, yaw), its distance d to the target per coordinate, the step height
    h and the swing's duration T (m, rad, s)."""
    s_, ds, _ = quintic(tau)
    b, db, _ = bump(tau)
    hs, T = swing[8], swing[9]
    r = ds / T
    out[0] = swing[0] + s_ * swing[4]
    out[1] = swing[1] + s_ * swing[5]
    out[2] = (swing[2] + s_ * swing[6]) + hs * b
    out[3] = swing[3] + s_ * swing[7]
    out[4] = r * swing[4]
    out[5] = r * swing[5]
    out[6] = r * swing[6] + hs * db / T
    out[7] = r * swing[7]


swing_foot = compiled(_swing_foot)
