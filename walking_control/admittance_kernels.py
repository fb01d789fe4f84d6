"""Compiled kernel of the foot admittance (``walking_control.admittance``; numba,
``walking_control.jit``).

``admittance_step``: one explicit-Euler tick of δ̇ = −λ_a J(F_z)⁻¹ (μ^c − μ) (nominal
Jacobian, or a given rate), the leaks, and the clamps of ``AdmittanceConfig`` — the
formulas of the admittance's module docstring.
"""

from __future__ import annotations

from walking_control.jit import compiled

__all__ = ["admittance_step"]


def _admittance_step(
    off, err, rate_in, use_rate_in, in_contact, track_cop, g, k, J_inv, tau, rl, ol, dt, out_off, out_rate
) -> int:
    """New offset and rate into out_off, out_rate; returns the clamp bit mask
    (bit i: rate component i clipped; bit 6 + i: offset component i clipped).

    Rate before the clamps: −off/τ when not ``in_contact``; else ``rate_in`` when
    ``use_rate_in``, otherwise g · blockdiag(I₃, I₃/k) J_inv err (g = −λ_a); the roll/pitch
    rows leak (−off/τ) when not ``track_cop``."""
    rate = out_rate
    if not in_contact:
        for i in range(6):
            rate[i] = -off[i] / tau
    else:
        if use_rate_in:
            for i in range(6):
                rate[i] = rate_in[i]
        else:
            gk = g / k
            for i in range(6):
                s = 0.0
                for j in range(6):
                    s += J_inv[i, j] * err[j]
                rate[i] = (g if i < 3 else gk) * s
        if not track_cop:
            rate[3] = -off[3] / tau
            rate[4] = -off[4] / tau
    clamped = 0
    for i in range(6):
        r0 = rate[i]
        r = min(max(r0, -rl[i]), rl[i])
        if r != r0:
            clamped |= 1 << i
        rate[i] = r
        o0 = off[i] + r * dt
        o = min(max(o0, -ol[i]), ol[i])
        if o != o0:
            clamped |= 1 << (6 + i)
        out_off[i] = o
    return clamped


admittance_step = compiled(_admittance_step)
