"""Compiled kernel of the online T_p estimate (``walking_control.tp_estimator``; numba,
``walking_control.jit``).

``tp_update`` is one tick of ``TpEstimator.update``: the first difference and low-pass
of the commanded and measured ZMP, the pause after a command jump or a support switch,
and the recursive least squares on both axes, on a state array laid out by ``STATE``;
``params`` by ``PARAMS`` (fixed per estimator). ``tp_of(state, params)`` is the
estimate itself. Returns the estimate of T_p (s) — the
prior ``tp0`` until ``min_samples`` updates —, or NaN (nothing done) if u or y has
fewer than two entries.
"""

from __future__ import annotations

import math

from walking_control.jit import compiled

__all__ = ["STATE", "STATE_SIZE", "PARAMS", "tp_of", "tp_update"]

#: the estimator's state: a, P, updates so far, ticks still quiet, whether the previous
#: raw sample and filtered sample exist, raw (u_x, u_y, y_x, y_y), filtered, previous filtered
STATE = {"a": 0, "P": 1, "samples": 2, "quiet": 3, "has_raw": 4, "raw": 5, "filt": 9, "has_prev": 13, "prev": 14}
STATE_SIZE = 18
#: fixed parameters: enabled (0/1), max_command_step, quiet ticks after a jump, low-pass
#: β, min_excitation, forgetting λ, a's clip [a_lo, a_hi], prior tp0, min_samples, dt
PARAMS: tuple[str, ...] = ("enabled", "max_command_step", "quiet_ticks", "beta", "min_excitation", "lam")
PARAMS += ("a_lo", "a_hi", "tp0", "min_samples", "dt")


def _tp_of(s, p) -> float:
    """T_p of state s: the prior until min_samples updates, else −dt / ln a."""
    if s[2] < p[9]:
        return p[8]
    return -p[10] / math.log(s[0])


def _tp_update(s, p, u, y, valid, switch) -> float:
    """See the module docstring (the formulas are ``TpEstimator``'s)."""
    if u.shape[0] < 2 or y.shape[0] < 2:
        return math.nan
    r0, r1, r2, r3 = u[0], u[1], y[0], y[1]
    finite = math.isfinite(r0) and math.isfinite(r1) and math.isfinite(r2) and math.isfinite(r3)
    if not (valid and p[0] != 0.0 and finite):
        s[4] = s[13] = 0.0  # restart the filters at the next sample
        return tp_of(s, p)
    had_raw = s[4] != 0.0
    p0, p1, p2, p3 = s[5], s[6], s[7], s[8]
    s[4], s[5], s[6], s[7], s[8] = 1.0, r0, r1, r2, r3
    if not had_raw:
        return tp_of(s, p)
    if switch or max(abs(r0 - p0), abs(r1 - p1)) > p[1]:
        s[3] = p[2]
    beta = p[3]
    s[9] += beta * ((r0 - p0) - s[9])
    s[10] += beta * ((r1 - p1) - s[10])
    s[11] += beta * ((r2 - p2) - s[11])
    s[12] += beta * ((r3 - p3) - s[12])
    had_prev = s[13] != 0.0
    pf0, pf1, pf2, pf3 = s[14], s[15], s[16], s[17]
    s[13], s[14], s[15], s[16], s[17] = 1.0, s[9], s[10], s[11], s[12]
    if not had_prev:
        return tp_of(s, p)
    if s[3] > 0.0:
        s[3] -= 1.0
        return tp_of(s, p)
    a, P, lam = s[0], s[1], p[5]
    for ax in range(2):
        phi = (pf2 if ax == 0 else pf3) - (pf0 if ax == 0 else pf1)  # ỹ_k − ũ_k
        target = s[11 + ax] - (pf0 if ax == 0 else pf1)  # ỹ_{k+1} − ũ_k
        if abs(phi) < p[4]:
            continue
        k = P * phi / (lam + phi * P * phi)
        a += k * (target - phi * a)
        P = (P - k * phi * P) / lam
        s[2] += 1.0
    s[0] = min(max(a, p[6]), p[7])
    s[1] = min(P, 1e14)
    return tp_of(s, p)


tp_of = compiled(_tp_of)
tp_update = compiled(_tp_update)
