"""Compiled kernels of the ZMP-COM tracker (``walking_control.zmp_com``); numba,
``walking_control.jit``.

``window_add`` adds one sample to the sliding-window integral of ``SlidingIntegral``: a
ring buffer of time stamps ``times`` (cap,) and samples ``samples`` (cap, dim) e·dt,
``ring`` = [index of the oldest, count, removals since the last exact re-sum] (int64),
``sums`` (dim,) the running sum: the new sample is added to the sum, then every sample
with t − t_sample ≥ window − 1e-9 max(1, |t|) is subtracted and forgotten. Returns 0,
or without changing anything −2 if t is before the newest sample, −3 if the buffer is
full (the caller grows it). The exact re-sum every 4096 removals is the caller's
(``math.fsum``).

``track`` is one tick of the tracker: the finiteness of its six 2-vectors and of dt,
the COM error's sample in the window, and the law
``zmp_cmd = zmp_ref − K_r (x − x^d) − k_i v`` clamped per axis to ``zmp_ref ± lim``;
``out`` (8,) = [zmp_cmd x, y, v x, y, zmp_cmd x, y again (the caller's copy), the COM
error x, y]. Returns −1 (nothing done) on a bad input, −4
(nothing done) when the exact re-sum is due (4096 removals since the last: the caller
re-sums and calls again), else as ``window_add``.
"""

from __future__ import annotations

import math

from walking_control.jit import compiled

__all__ = ["window_add", "track"]


def _window_add(times, samples, ring, sums, e, dt, t, window) -> int:
    """See the module docstring."""
    cap = times.shape[0]
    head, count = ring[0], ring[1]
    if count > 0 and t < times[(head + count - 1) % cap]:
        return -2
    if count == cap:
        return -3
    dim = sums.shape[0]
    k = (head + count) % cap
    times[k] = t
    for i in range(dim):
        inc = e[i] * dt
        samples[k, i] = inc
        sums[i] = sums[i] + inc
    count += 1
    horizon = window - 1e-9 * max(1.0, abs(t))
    while count > 0 and t - times[head] >= horizon:
        for i in range(dim):
            sums[i] = sums[i] - samples[head, i]
        head = (head + 1) % cap
        count -= 1
        ring[2] += 1
    ring[0], ring[1] = head, count
    return 0


window_add = compiled(_window_add)


def _finite2(v) -> bool:
    return v.shape[0] == 2 and math.isfinite(v[0]) and math.isfinite(v[1])


_finite2_c = compiled(_finite2)


def _track(c_r, cd_r, z_r, c_m, cd_m, z_m, dt, t, gains, times, samples, ring, sums, out) -> int:
    """See the module docstring; gains = [k_r1, k_r2, k_r3, k_i, lim, window]."""
    ok = _finite2_c(c_r) and _finite2_c(cd_r) and _finite2_c(z_r)
    if not (ok and _finite2_c(c_m) and _finite2_c(cd_m) and _finite2_c(z_m) and math.isfinite(dt) and dt > 0.0):
        return -1
    if ring[2] >= 4096:
        return -4
    e = out[6:8]
    e[0] = c_m[0] - c_r[0]
    e[1] = c_m[1] - c_r[1]
    code = window_add(times, samples, ring, sums, e, dt, t, gains[5])
    if code < 0:
        return code
    k1, k2, k3, ki, lim = gains[0], gains[1], gains[2], gains[3], gains[4]
    for i in range(2):
        o = -(k1 * e[i] + k2 * (cd_m[i] - cd_r[i]) + k3 * (z_m[i] - z_r[i])) - ki * sums[i]
        o = min(max(o, -lim), lim)
        out[i] = z_r[i] + o
        out[2 + i] = sums[i]
        out[4 + i] = out[i]
    return 0


track = compiled(_track)
