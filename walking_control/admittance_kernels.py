"""Compiled kernel of the foot admittance (``walking_control.admittance``; numba,
``walking_control.jit``).

``sole_mu``: μ = [f, x_CoP, y_CoP, Γ_z] of a wrench at the sole centre;
``tracking_error``: the measured μ and the error μ^c − μ a support foot's admittance
tracks; ``admittance_step``: one explicit-Euler tick of δ̇ = −λ_a J(F_z)⁻¹ (μ^c − μ) (nominal
Jacobian, or a given rate), the leaks, and the clamps of ``AdmittanceConfig`` — the
formulas of the admittance's module docstring; ``kf_law``: the sole's k_f laws
(``sole_fem.kf_law.kf_of`` compiled: one definition) and ``foot_kf`` the admittance's
choice among them; ``foot_tick``: one foot's tick with the nominal Jacobian (support,
swing or hold) into one row (``ROW``); ``feet_tick``: both feet in one call.
"""

from __future__ import annotations

import math

import numpy as np

from sole_fem.kf_law import kf_of
from walking_control.jit import compiled

__all__ = [
    "ROW",
    "ROW_SIZE",
    "LEAK",
    "SUPPORT",
    "HOLD",
    "LINEAR_LAW",
    "PARAMS",
    "PARAMS_SIZE",
    "kf_spec",
    "sole_mu",
    "tracking_error",
    "admittance_step",
    "kf_law",
    "foot_kf",
    "foot_tick",
    "feet_tick",
]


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


#: a foot's row, written by ``foot_tick``: name -> (start, stop)
ROW = {
    "offset": (0, 6),  # δ, the state
    "rate": (6, 12),  # δ̇ after the clamps
    "mu": (12, 18),  # the measured μ (kept from the previous row when not measured)
    "error": (18, 24),  # the tracked error μ^c − μ (zeros off contact)
    "returned": (24, 30),  # a copy of δ, the caller's
    "cop_tracked": (30, 31),  # 1.0 / 0.0
    "clamped": (31, 32),  # the clamp bit mask (``admittance_step``)
}
ROW_SIZE = 32
#: the modes of ``foot_tick``: swing (the offset leaks), support (tracked), hold
LEAK, SUPPORT, HOLD = 0, 1, 2
#: the k_f law code of a sole without a fitted law under the "fitted" phase: the linear
#: sole's own law k_f = F_z0 / max(F_z, fz_min) (the other codes: ``sole_fem.kf_law.KF_LAWS``)
LINEAR_LAW = -1
#: the fixed parameters of ``foot_tick``: name -> (start, stop)
PARAMS = {
    "J_inv": (0, 36),  # J(μ0)⁻¹, row-major
    "rate_limit": (36, 42),
    "offset_limit": (42, 48),
    "g": (48, 49),  # −λ_a (1/s)
    "tau": (49, 50),  # the leak's time constant (s)
    "fz_min": (50, 51),  # N
}
PARAMS_SIZE = 51

kf_law = compiled(kf_of)


def kf_spec(code: int, p, xs, ys) -> np.ndarray:
    """One k_f law as ``foot_kf`` reads it: [code, n, p (7 entries, zero-padded), xs (n),
    ys (n)] (code, p, xs, ys as ``SoleModel.kf_law`` gives them, or ``LINEAR_LAW`` with
    p = [F_z0])."""
    n = len(xs)
    if len(p) > 7 or len(ys) != n or n < 1:
        raise ValueError(
            f"a k_f law needs at most 7 parameters and two tables of one length, got {p!r}, {xs!r}, {ys!r}"
        )
    return np.array([float(code), float(n), *p, *([0.0] * (7 - len(p))), *xs, *ys], dtype=float)


def _foot_kf(fz, spec, fz_min) -> float:
    """k_f at the measured F_z (N) of the law spec (``kf_spec``): the sole's law
    ``sole_fem.kf_law.kf_of`` at max(F_z, 0), or for ``LINEAR_LAW`` F_z0 / max(F_z,
    fz_min)."""
    law, n = int(spec[0]), int(spec[1])
    if law == LINEAR_LAW:
        return spec[2] / max(fz, fz_min)
    return kf_law(max(fz, 0.0), law, spec[2:9], spec[9 : 9 + n], spec[9 + n : 9 + 2 * n])


foot_kf = compiled(_foot_kf)


def _foot_tick(mode, target, wrench, prev, params, dt, spec, out) -> int:
    """One foot's tick with the nominal Jacobian into a new row out (``ROW``) from its
    previous row prev. mode ``HOLD``: δ kept, δ̇ = 0 (μ, the error and the flag kept);
    ``LEAK``: ``admittance_step`` off contact (error zeros, μ kept); ``SUPPORT``:
    ``tracking_error`` (into out's μ and error), k_f = ``foot_kf`` of the law spec at the
    wrench's F_z, then ``admittance_step`` in contact. params: ``PARAMS``. Returns −1 if
    in support target or wrench has a non-finite entry (out incomplete), else the
    ``tracking_error`` code (0 off support)."""
    if mode == HOLD:
        for i in range(ROW_SIZE):
            out[i] = prev[i]
        for i in range(6):
            out[6 + i] = 0.0
            out[24 + i] = prev[i]
        out[31] = 0.0
        return 0
    g, tau, fz_min = params[48], params[49], params[50]
    code = 0
    k = 1.0
    if mode == SUPPORT:
        code = tracking_error(target, wrench, fz_min, out[12:18], out[18:24])
        if code < 0:
            return -1
        k = foot_kf(wrench[2], spec, fz_min)
    else:
        for i in range(6):
            out[12 + i] = prev[12 + i]
            out[18 + i] = 0.0
    track = code >= 2
    out[30] = 1.0 if track else 0.0
    err = out[18:24]
    J_inv = params[0:36].reshape((6, 6))
    clamped = admittance_step(
        prev[0:6], err, err, False, mode == SUPPORT, track, g, k, J_inv, tau, params[36:42], params[42:48], dt,
        out[0:6], out[6:12],
    )  # fmt: skip
    for i in range(6):
        out[24 + i] = out[i]
    out[31] = clamped
    return code


foot_tick = compiled(_foot_tick)


def _feet_tick(mode_R, mode_L, targets, wrenches, prev_R, prev_L, params, dt, spec, out) -> int:
    """``foot_tick`` of both feet (right, left) in one call: targets, wrenches (2, 6),
    out (2, ``ROW_SIZE``). Returns both clamp masks, the right's in bits 0-11 and the
    left's in bits 12-23, or −1 / −2 if the right / left foot's inputs are not finite
    (``foot_tick``; out then incomplete)."""
    if foot_tick(mode_R, targets[0], wrenches[0], prev_R, params, dt, spec, out[0]) < 0:
        return -1
    if foot_tick(mode_L, targets[1], wrenches[1], prev_L, params, dt, spec, out[1]) < 0:
        return -2
    return int(out[0, 31]) | (int(out[1, 31]) << 12)


sole_mu = compiled(_sole_mu)
tracking_error = compiled(_tracking_error)
admittance_step = compiled(_admittance_step)
feet_tick = compiled(_feet_tick)
