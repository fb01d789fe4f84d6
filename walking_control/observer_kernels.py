"""Compiled kernels of the state observer (``walking_control.observer``); numba,
``walking_control.jit``.

``sole_wrench`` moves an ankle F/T reading to the sole frame (``foot_forces``: the normal
forces of both feet, for the contact detection). One tick of the observer
is two kernels around Pinocchio's forward kinematics: ``prepare`` (the finiteness test
of the readings, both sole-frame wrenches and their normal forces, the base
orientation's quaternion and the pelvis angular velocity) and ``estimate`` (the
finiteness test of the anchors, the anchor weight ``anchor_weight``, anchoring, COM,
COM velocity and its low-pass, per-foot μ, ground CoPs, ZMP), both writing one output
row laid out by ``SLOTS`` followed by the configuration, and keeping the observer's
state in one array (``STATE``); ``estimate`` reads the observer's constants from one
array (``PARAMS``). The formulas are those of the observer's module docstring.
"""

from __future__ import annotations

import math

import numpy as np

from walking_control.jit import compiled

__all__ = ["SLOTS", "ROW", "PARAMS", "STATE", "sole_wrench", "foot_forces", "anchor_weight", "prepare", "estimate"]

#: name -> (start, stop) in the row ``estimate`` writes
SLOTS = {
    "com": (0, 3),
    "comd_raw": (3, 6),
    "p_sole": (6, 12),
    "base": (12, 15),
    "anchors": (15, 21),
    "mu": (21, 33),
    "cop_world": (33, 37),
    "zmp": (37, 39),
    "zmp_valid": (39, 40),
    "contact": (40, 42),
    "wrench_sole": (42, 54),
    "R_sole": (54, 72),
    "comd": (72, 75),
    "fz": (75, 77),
}
ROW = 77
#: the observer's constants ``estimate`` reads: use_C, kinematic, fz_min, h, alpha, C (3 × 6)
PARAMS = 23
#: the observer's state the kernels keep: [started, ċ (3), c (3)] (the velocity filter), ω (3)
STATE = 10


def _sole_wrench(R, p, ft, out) -> None:
    """out = [f_s, τ_s]: f_s = R f, τ_s = R τ + p × f_s (R, p: the sole ← sensor transform)."""
    fx, fy, fz, tx, ty, tz = ft[0], ft[1], ft[2], ft[3], ft[4], ft[5]
    f0 = R[0, 0] * fx + R[0, 1] * fy + R[0, 2] * fz
    f1 = R[1, 0] * fx + R[1, 1] * fy + R[1, 2] * fz
    f2 = R[2, 0] * fx + R[2, 1] * fy + R[2, 2] * fz
    out[0] = f0
    out[1] = f1
    out[2] = f2
    out[3] = R[0, 0] * tx + R[0, 1] * ty + R[0, 2] * tz + p[1] * f2 - p[2] * f1
    out[4] = R[1, 0] * tx + R[1, 1] * ty + R[1, 2] * tz + p[2] * f0 - p[0] * f2
    out[5] = R[2, 0] * tx + R[2, 1] * ty + R[2, 2] * tz + p[0] * f1 - p[1] * f0


def _foot_forces(X_ft, ftR, ftL):
    """(F_z right, F_z left) of two ankle F/T readings in the sole frames (X_ft: as in
    ``prepare``)."""
    w = np.empty(6)
    sole_wrench(X_ft[0, :, 0:3], X_ft[0, :, 3], ftR, w)
    fz_R = w[2]
    sole_wrench(X_ft[1, :, 0:3], X_ft[1, :, 3], ftL, w)
    return fz_R, w[2]


def _finite(a) -> bool:
    """Whether every entry of the 1-D array a is finite."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    return True


def _anchor_weight(fzR, fzL, anchored_R, anchored_L, w, fz_min):
    """The right foot's anchor weight: F_z,R / (F_z,R + F_z,L) over the anchored feet
    (negative forces count as 0) once they carry 2 fz_min, else all on the one foot
    anchored, else w (the last weight) kept."""
    gR = max(fzR, 0.0) if anchored_R else 0.0
    gL = max(fzL, 0.0) if anchored_L else 0.0
    total = gR + gL
    if total >= 2.0 * fz_min:
        return gR / total
    if anchored_R != anchored_L:
        return 1.0 if anchored_R else 0.0
    return w


def _prepare(out, qj, R_imu, R_base, ftR, ftL, dq, gyro, X_ft, state, v):
    """The work of one tick before the kinematics. Returns (code, F_z right, F_z left):
    code 0 if every reading (qj, R_imu, ftR, ftL, dq, gyro) is finite, else 1 (and
    nothing is written, the forces are 0).

    out: (ROW + nq,): the row, then the configuration q. Writes the two sole-frame
    wrenches and F_z into the row (X_ft: (2, 3, 4), each foot's sole ← sensor rotation
    and translation); q with the base at the origin, oriented by R_base (its quaternion
    x, y, z, w, Eigen's rotation-matrix conversion), joints qj; ``state[7:10]`` (``STATE``)
    = R_imu gyro (pelvis angular velocity, world); v[6:] = dq (the velocity of the
    kinematic pass, base at rest: v[:6] is left as it is)."""
    q = out[ROW:]
    om = state[7:10]
    for r in range(3):
        for c in range(3):
            if not math.isfinite(R_imu[r, c]):
                return 1, 0.0, 0.0
    if not (finite(qj) and finite(ftR) and finite(ftL) and finite(dq) and finite(gyro)):
        return 1, 0.0, 0.0
    sole_wrench(X_ft[0, :, 0:3], X_ft[0, :, 3], ftR, out[42:48])
    sole_wrench(X_ft[1, :, 0:3], X_ft[1, :, 3], ftL, out[48:54])
    fzR, fzL = out[44], out[50]
    out[75] = fzR
    out[76] = fzL
    m = R_base
    t = m[0, 0] + m[1, 1] + m[2, 2]
    q[0] = q[1] = q[2] = 0.0
    if t > 0.0:
        t = math.sqrt(t + 1.0)
        q[6] = 0.5 * t
        t = 0.5 / t
        q[3] = (m[2, 1] - m[1, 2]) * t
        q[4] = (m[0, 2] - m[2, 0]) * t
        q[5] = (m[1, 0] - m[0, 1]) * t
    else:
        i = 0
        if m[1, 1] > m[0, 0]:
            i = 1
        if m[2, 2] > m[i, i]:
            i = 2
        j = (i + 1) % 3
        k = (j + 1) % 3
        t = math.sqrt(m[i, i] - m[j, j] - m[k, k] + 1.0)
        q[3 + i] = 0.5 * t
        t = 0.5 / t
        q[6] = (m[k, j] - m[j, k]) * t
        q[3 + j] = (m[j, i] + m[i, j]) * t
        q[3 + k] = (m[k, i] + m[i, k]) * t
    for i in range(qj.shape[0]):
        q[7 + i] = qj[i]
    for i in range(dq.shape[0]):
        v[6 + i] = dq[i]
    for r in range(3):
        om[r] = R_imu[r, 0] * gyro[0] + R_imu[r, 1] * gyro[1] + R_imu[r, 2] * gyro[2]
    return 0, fzR, fzL


def _estimate(out, oR, RR, oL, RL, com0, vc, vR, vL, aR, aL, params, state, relocate, anchored_R, anchored_L, w, dt):
    """One tick of the observer after the kinematics (base at the origin, IMU orientation).
    Returns (code, w, contact, zmp_valid): code 0, or 2 if an anchor (aR, aL) is not
    finite (then nothing is written and w is returned as given); w the right foot's
    anchor weight, updated from the weight so far (``anchor_weight`` of the anchored
    feet, ``anchored_R`` / ``anchored_L``); contact 2 c_R + c_L of the feet's contact
    flags; zmp_valid whether the ZMP was written.

    out: (ROW + nq,) as ``prepare`` left it: the row (``SLOTS``), its ``wrench_sole``
    and ``fz`` slots holding the two sole-frame wrenches, then the configuration q, its
    base position set here to the anchored one (``base``). oR, RR, oL, RL: the sole
    positions (3,) and orientations (3, 3); com0: the COM; vc, vR, vL: the velocities
    (world axes) of the COM and of both sole frames from the joint velocities alone (base
    at rest: J q̇_j), used when kinematic; aR, aL: anchors; params (``PARAMS``): use_C,
    kinematic (1.0 / 0.0), fz_min, h, alpha, then the deflection rows
    C = −(K6⁻¹)[:3] (3 × 6, used when use_C); relocate: −1, 0 or 1. state (``STATE``):
    the velocity filter [started, ċ (3), c (3)] of the last tick, updated, then the
    pelvis angular velocity ω (world, from ``prepare``): the raw velocity is the
    kinematic one, or (c − c_prev) / dt (zero at the first tick), then
    ċ ← ċ + alpha (raw − ċ) (the raw value at the first tick)."""
    q = out[ROW:]
    vel = state[0:7]
    om = state[7:10]
    use_C = params[0] != 0.0
    kinematic = params[1] != 0.0
    fz_min, h, alpha = params[2], params[3], params[4]
    C = params[5:23].reshape((3, 6))
    if not (finite(aR) and finite(aL)):
        return 2, w, 0, False
    w = anchor_weight(out[75], out[76], anchored_R, anchored_L, w, fz_min)
    w1 = 1.0 - w
    sR = np.empty(3)
    sL = np.empty(3)
    dR = np.zeros(3)
    dL = np.zeros(3)
    for i in range(2):
        wr = out[42 + 6 * i : 48 + 6 * i]
        if use_C and wr[2] >= fz_min:
            Rm = RR if i == 0 else RL
            d = dR if i == 0 else dL
            dp = np.empty(3)
            for r in range(3):
                s = 0.0
                for c in range(6):
                    s += C[r, c] * wr[c]
                dp[r] = s
            for r in range(3):
                d[r] = Rm[r, 0] * dp[0] + Rm[r, 1] * dp[1] + Rm[r, 2] * dp[2]
    for k in range(3):
        sR[k] = aR[k] + dR[k]
        sL[k] = aL[k] + dL[k]
        out[15 + k] = aR[k]
        out[18 + k] = aL[k]
    if relocate == 0:
        for k in range(3):
            sR[k] = sL[k] + oR[k] - oL[k]
            out[15 + k] = sR[k] - dR[k]
    elif relocate == 1:
        for k in range(3):
            sL[k] = sR[k] + oL[k] - oR[k]
            out[18 + k] = sL[k] - dL[k]
    for k in range(3):
        b = w * (sR[k] - oR[k]) + w1 * (sL[k] - oL[k])
        out[12 + k] = b
        q[k] = b
        out[k] = com0[k] + b
        out[6 + k] = oR[k] + b
        out[9 + k] = oL[k] + b
        for c in range(3):
            out[54 + k * 3 + c] = RR[k, c]
            out[63 + k * 3 + c] = RL[k, c]
    if kinematic:
        vj = np.empty(3)
        for r in range(3):
            vj[r] = vc[r] - (w * vR[r] + w1 * vL[r])
        r0 = out[0] - w * out[6] - w1 * out[9]
        r1 = out[1] - w * out[7] - w1 * out[10]
        r2 = out[2] - w * out[8] - w1 * out[11]
        out[3] = om[1] * r2 - om[2] * r1 + vj[0]
        out[4] = om[2] * r0 - om[0] * r2 + vj[1]
        out[5] = om[0] * r1 - om[1] * r0 + vj[2]
    elif vel[0] != 0.0:
        for k in range(3):
            out[3 + k] = (out[k] - vel[4 + k]) / dt
    # COM velocity low-pass (the raw value at the first tick; zero if differenced)
    for k in range(3):
        if vel[0] == 0.0:
            v = out[3 + k] if kinematic else 0.0
            if not kinematic:
                out[3 + k] = 0.0
        else:
            v = vel[1 + k] + alpha * (out[3 + k] - vel[1 + k])
        out[72 + k] = v
        vel[1 + k] = v
        vel[4 + k] = out[k]
    vel[0] = 1.0
    # per-foot μ (sole frame, top face), ground CoP and world force
    g = np.empty((2, 3))
    fw = np.empty((2, 3))
    for i in range(2):
        wr = out[42 + 6 * i : 48 + 6 * i]
        fx, fy, fz, tx, ty, tz = wr[0], wr[1], wr[2], wr[3], wr[4], wr[5]
        Rm = RR if i == 0 else RL
        p = out[6 + 3 * i : 9 + 3 * i]
        mu = out[21 + 6 * i : 27 + 6 * i]
        on = fz >= fz_min
        out[40 + i] = 1.0 if on else 0.0
        if on:
            x, y = -ty / fz, tx / fz
            mu[0], mu[1], mu[2], mu[3], mu[4] = fx, fy, fz, x, y
            mu[5] = tz - (x * fy - y * fx)
            # moment at the point h below the sole origin: τ_g = τ + (0, 0, h) × f
            lx, ly = -(ty + h * fx) / fz, (tx - h * fy) / fz
        else:
            mu[:] = 0.0
            lx = ly = 0.0
        for k in range(3):
            g[i, k] = p[k] + Rm[k, 0] * lx + Rm[k, 1] * ly - Rm[k, 2] * h
            fw[i, k] = Rm[k, 0] * fx + Rm[k, 1] * fy + Rm[k, 2] * fz
        out[33 + 2 * i] = g[i, 0]
        out[34 + 2 * i] = g[i, 1]
    # ZMP of the feet in contact on the horizontal plane at their weighted height
    Fz = 0.0
    for i in range(2):
        if out[40 + i] != 0.0:
            Fz += fw[i, 2]
    if (out[40] != 0.0 or out[41] != 0.0) and Fz > 0:
        O0 = O1 = O2 = 0.0
        for i in range(2):
            if out[40 + i] != 0.0:
                f2 = fw[i, 2]
                O0 += f2 * g[i, 0]
                O1 += f2 * g[i, 1]
                O2 += f2 * g[i, 2]
        O0, O1, O2 = O0 / Fz, O1 / Fz, O2 / Fz
        tx = ty = 0.0
        for i in range(2):
            if out[40 + i] != 0.0:
                d0, d1, d2 = g[i, 0] - O0, g[i, 1] - O1, g[i, 2] - O2
                tx += d1 * fw[i, 2] - d2 * fw[i, 1]
                ty += d2 * fw[i, 0] - d0 * fw[i, 2]
        out[37] = O0 - ty / Fz
        out[38] = O1 + tx / Fz
        out[39] = 1.0
    else:
        out[39] = 0.0
    return 0, w, (2 if out[40] != 0.0 else 0) + (1 if out[41] != 0.0 else 0), out[39] != 0.0


sole_wrench = compiled(_sole_wrench)
foot_forces = compiled(_foot_forces)
finite = compiled(_finite)
anchor_weight = compiled(_anchor_weight)
prepare = compiled(_prepare)
estimate = compiled(_estimate)
