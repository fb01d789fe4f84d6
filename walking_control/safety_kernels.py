"""Compiled kernel of the sensor guard's common case (``walking_control.safety``; numba,
``walking_control.jit``).

``readings_clean``: whether one tick's readings pass every check of
``SensorGuard`` at once — the time is finite and advances; encoders and joint rates finite and
within their limits (|x − centre| ≤ half range); every encoder within ``stuck_motion``
of its command (so none can be stuck); the gyro within ``gyro_max``; the IMU
orientation a rotation (‖R‖²_F = 3 to 1e-3) that turned no more than the gyro allows
plus ``imu_jump``; both wrenches finite, |f| ≤ ``fmax`` and f_z ≥ −``pull_max``. NaN
fails every comparison, so a non-finite value is never clean. Clean readings are also
kept for the next tick's checks, in one array ``keep`` laid out by ``keep_slots`` (nj joints):
R, q, the gyro and both wrenches copied into it, and the stuck-encoder counters zeroed;
otherwise nothing is written.
"""

from __future__ import annotations

import math

from walking_control.jit import compiled

__all__ = ["keep_size", "keep_slots", "readings_clean"]


def keep_slots(nj: int) -> dict:
    """name -> (start, stop) in ``keep`` for nj joints: the last accepted IMU orientation
    (3 × 3, row major), encoders, gyro, wrenches (right, left: 2 × 6), then the
    stuck-encoder counters (whole numbers)."""
    return {
        "R": (0, 9),
        "q": (9, 9 + nj),
        "gyro": (9 + nj, 12 + nj),
        "ft": (12 + nj, 24 + nj),
        "same": (24 + nj, 24 + 2 * nj),
    }


def keep_size(nj: int) -> int:
    """Length of ``keep`` for nj joints."""
    return 24 + 2 * nj


def _readings_clean(t, prev_t, q, dq, q_cmd, gyro, R, f_right, f_left, consts, keep) -> bool:
    """True if the readings pass every check (module docstring; then they are kept in
    ``keep``, ``keep_slots``); units as in ``SafetyConfig`` (s, rad, rad/s, N). consts (4 nj + 6,):
    the centres of the encoders' and the joint rates' ranges, then their half ranges, then
    stuck_motion, gyro_max, dt, imu_jump, fmax, pull_max."""
    if not (t > prev_t and math.isfinite(t)):
        return False
    nj = q.shape[0]
    mid, half = consts[: 2 * nj], consts[2 * nj : 4 * nj]
    p = 4 * nj
    stuck_motion, gyro_max, dt, imu_jump, fmax, pull_max = (
        consts[p],
        consts[p + 1],
        consts[p + 2],
        consts[p + 3],
        consts[p + 4],
        consts[p + 5],
    )
    for j in range(nj):
        if not abs(q[j] - mid[j]) <= half[j]:
            return False
        if not abs(dq[j] - mid[nj + j]) <= half[nj + j]:
            return False
        if not abs(q[j] - q_cmd[j]) < stuck_motion:
            return False
    gx, gy, gz = gyro[0], gyro[1], gyro[2]
    wn = math.sqrt(gx * gx + gy * gy + gz * gz)
    if not wn <= gyro_max:
        return False
    rr = 0.0
    rp = 0.0
    for i in range(3):
        for k in range(3):
            rr += R[i, k] * R[i, k]
            rp += keep[3 * i + k] * R[i, k]  # the last accepted R
    if not abs(rr - 3.0) <= 1e-3:
        return False
    c = min(1.0, max(-1.0, (rp - 1.0) / 2.0))  # cos of the angle of R_prevᵀ R
    if not math.acos(c) <= wn * dt + imu_jump:
        return False
    for w in (f_right, f_left):
        a, b, cz = w[0], w[1], w[2]
        if not (math.sqrt(a * a + b * b + cz * cz) <= fmax and cz >= -pull_max and math.isfinite(w[3] + w[4] + w[5])):
            return False
    for i in range(3):
        for k in range(3):
            keep[3 * i + k] = R[i, k]
    for j in range(nj):
        keep[9 + j] = q[j]
        keep[24 + nj + j] = 0.0  # the stuck counters
    for i in range(3):
        keep[9 + nj + i] = gyro[i]
    for k in range(6):
        keep[12 + nj + k] = f_right[k]
        keep[18 + nj + k] = f_left[k]
    return True


readings_clean = compiled(_readings_clean)
