"""Stability of the foot admittance's sampled loop on a plant that is not the sole model
(docs/stabilizer.md §4): the spectral radius of one μ row's loop and the gain at which it
reaches 1. ``cosim.admittance_ident`` fits the plant (static ratio, dead time, lag) on the
co-simulated robot and reads its margins from here.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["cop_loop_radius", "critical_gain"]


def cop_loop_radius(gain: float, ratio: float, delay_ticks: int = 0, lag_s: float = 0.0, dt: float = 0.005) -> float:
    """Spectral radius of one μ row's sampled admittance loop (docs/stabilizer.md §4).

    Controller: δ_{k+1} = δ_k + g J_m⁻¹ (μ^c − μ_k), g = −λ_a dt (``gain``). Plant: the
    measured row follows the offset with static ratio r = J_plant / J_m (``ratio``), a
    first-order lag of time constant ``lag_s`` (a = exp(−dt/τ)) and ``delay_ticks`` ticks
    of dead time beyond the ideal loop (in which the reading at tick k+1 already shows
    δ_{k+1}): x_{k+1} = a x_k + (1 − a) δ_{k+1−d}. The characteristic polynomial is
    (z − 1)(z − a) z^{d−1} + g r (1 − a) = 0 for d ≥ 1 and (z − 1)(z − a) + g r (1 − a) z
    for d = 0; the loop is stable iff the radius is < 1. Without lag or delay the error
    shrinks by (1 − g r) per tick (stable iff 0 < g r < 2; the paper's g = 1 is dead-beat).
    """
    a = math.exp(-dt / lag_s) if lag_s > 0 else 0.0
    d = int(delay_ticks)
    if d < 0:
        raise ValueError(f"delay_ticks must be >= 0, got {delay_ticks!r}")
    gr = float(gain) * float(ratio) * (1.0 - a)
    base = np.polymul([1.0, -1.0], [1.0, -a])
    if d == 0:
        poly = np.polyadd(base, [gr, 0.0])
    else:
        poly = np.polyadd(np.polymul(base, [1.0] + [0.0] * (d - 1)), [gr])
    return float(np.max(np.abs(np.roots(poly))))


def critical_gain(ratio: float, delay_ticks: int = 0, lag_s: float = 0.0, dt: float = 0.005) -> float:
    """The gain g = −λ_a dt at which ``cop_loop_radius`` reaches 1 (bisection; ratio > 0)."""
    if not ratio > 0:
        raise ValueError(f"ratio must be > 0, got {ratio!r}")
    lo, hi = 0.0, 1.0
    while cop_loop_radius(hi, ratio, delay_ticks, lag_s, dt) < 1.0:
        hi *= 2.0
        if hi > 1e6:
            return math.inf
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if cop_loop_radius(mid, ratio, delay_ticks, lag_s, dt) < 1.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
