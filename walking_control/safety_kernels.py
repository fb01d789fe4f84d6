"""Compiled kernel of the sensor guard's common case (``walking_control.safety``; numba,
``walking_control.jit``).

``readings_clean``: whether one tick's readings pass every check of
``SensorGuard`` at once — the time advances; encoders and joint rates finite and
within their limits (|x − centre| ≤ half range); every encoder within ``stuck_motion``
of its command (so none can be stuck); the gyro within ``gyro_max``; the IMU
orientation a rotation (‖R‖²_F = 3 to 1e-3) that turned no more than the gyro allows
plus ``imu_jump``; both wrenches finite, |f| ≤ ``fmax`` and f_z ≥ −``pull_max``. NaN
fails every comparison, so a non-finite value is never clean. Clean readings are also
kept for the next tick's checks: q, R, the gyro and both wrenches copied into
``keep_q``, ``prev_R``, ``keep_gyro``, ``keep_ft`` (2, 6), and the stuck-encoder
counters ``same`` zeroed; otherwise nothing is written.
"""

from __future__ import annotations

import math

from walking_control.jit import compiled

__all__ = ["readings_clean"]


def _readings_clean(
    t, prev_t, q, dq, q_cmd, gyro, R, f_right, f_left, bounds, params, prev_R, keep_q, keep_gyro, keep_ft, same
) -> bool:
    """True if the readings pass every check (module docstring; then they are kept);
    units as in ``SafetyConfig`` (s, rad, rad/s, N). bounds (4 nj,): the centres of the
    encoders' and the joint rates' ranges, then their half ranges; params: stuck_motion,
    gyro_max, dt, imu_jump, fmax, pull_max."""
    if not t > prev_t:
        return False
    nj = q.shape[0]
    mid, half = bounds[: 2 * nj], bounds[2 * nj :]
    stuck_motion, gyro_max, dt, imu_jump, fmax, pull_max = (
        params[0],
        params[1],
        params[2],
        params[3],
        params[4],
        params[5],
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
            rp += prev_R[i, k] * R[i, k]
    if not abs(rr - 3.0) <= 1e-3:
        return False
    c = min(1.0, max(-1.0, (rp - 1.0) / 2.0))  # cos of the angle of R_prevᵀ R
    if not math.acos(c) <= wn * dt + imu_jump:
        return False
    for w in (f_right, f_left):
        a, b, cz = w[0], w[1], w[2]
        if not (math.sqrt(a * a + b * b + cz * cz) <= fmax and cz >= -pull_max and math.isfinite(w[3] + w[4] + w[5])):
            return False
    for j in range(nj):
        keep_q[j] = q[j]
        same[j] = 0
    for i in range(3):
        keep_gyro[i] = gyro[i]
        for k in range(3):
            prev_R[i, k] = R[i, k]
    for k in range(6):
        keep_ft[0, k] = f_right[k]
        keep_ft[1, k] = f_left[k]
    return True


readings_clean = compiled(_readings_clean)
