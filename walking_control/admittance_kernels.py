"""Compiled kernel of the foot admittance (``walking_control.admittance``; numba,
``walking_control.jit``).

``sole_mu``: μ = [f, x_CoP, y_CoP, Γ_z] of a wrench at the sole centre;
``tracking_error``: the measured μ and the error μ^c − μ a support foot's admittance
tracks; ``admittance_step``: one explicit-Euler tick of δ̇ = −λ_a J(F_z)⁻¹ (μ^c − μ) (nominal
Jacobian, or a given rate), the leaks, and the clamps of ``AdmittanceConfig`` — the
formulas of the admittance's module docstring; ``support_tick``: the two in one call, a
support foot's tick with the nominal Jacobian.
"""

from __future__ import annotations

import math

from walking_control.jit import compiled

__all__ = ["sole_mu", "tracking_error", "admittance_step", "support_tick"]


def _sole_mu(wrench, fz_min, out) -> bool:
    """out = μ of the wrench [f, τ] (sole centre, sole frame): [f, −τ_y/F_z, τ_x/F_z,
    τ_z − x f_y + y f_x]; below fz_min the CoP is put at the centre and Γ_z = τ_z.
    Returns whether the CoP is valid (F_z ≥ fz_min)."""
    fx, fy, fz, tx, ty, tz = wrench[0], wrench[1], wrench[2], wrench[3], wrench[4], wrench[5]
    out[0] = fx
    out[1] = fy
    out[2] = fz
    if fz < fz_min:
        out[3] = 0.0
        out[4] = 0.0
        out[5] = tz
        return False
    x, y = -ty / fz, tx / fz
    out[3] = x
    out[4] = y
    out[5] = tz - x * fy + y * fx
    return True


def _tracking_error(target, wrench, fz_min, mu, err) -> int:
    """mu = μ of the measured wrench, err = target − mu with the CoP rows zeroed unless
    the CoP is tracked (valid and the target's F_z ≥ fz_min). Returns −1 if target or
    wrench has a non-finite entry (nothing written), else bit 0: CoP valid, bit 1: CoP
    tracked."""
    for i in range(6):
        if not (math.isfinite(target[i]) and math.isfinite(wrench[i])):
            return -1
    valid = sole_mu(wrench, fz_min, mu)
    track = valid and target[2] >= fz_min
    for i in range(6):
        err[i] = target[i] - mu[i]
    if not track:
        err[3] = 0.0
        err[4] = 0.0
    return (1 if valid else 0) | (2 if track else 0)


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


def _support_tick(target, wrench, fz_min, mu, err, off, g, k, J_inv, tau, rl, ol, dt, out_off, out_rate):
    """A support foot's tick with the nominal Jacobian: ``tracking_error`` (into mu, err),
    then ``admittance_step`` in contact from err (its CoP rows leak unless tracked).
    Returns (code, clamped): the ``tracking_error`` code (−1: a non-finite entry, nothing
    else done) and the clamp bit mask."""
    code = tracking_error(target, wrench, fz_min, mu, err)
    if code < 0:
        return code, 0
    clamped = admittance_step(off, err, err, False, True, code >= 2, g, k, J_inv, tau, rl, ol, dt, out_off, out_rate)
    return code, clamped


sole_mu = compiled(_sole_mu)
tracking_error = compiled(_tracking_error)
admittance_step = compiled(_admittance_step)
support_tick = compiled(_support_tick)
