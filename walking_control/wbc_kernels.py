"""Compiled kernels of the whole-body QP (``walking_control.wbc``); numba,
``walking_control.jit``.

``assemble_and_solve`` builds the QP of one tick from the weighted task rows and solves
it *without* its box constraints by Cholesky; it reports whether that minimizer lies
inside the box (or that a task error is not finite). The QP is strictly convex (the damping/posture diagonal is > 0), so a
minimizer of the unconstrained problem that satisfies the bounds is the constrained
minimizer too (its KKT conditions hold with zero multipliers); only otherwise does the
caller hand the same (H, g, box) to ProxSuite. H is summed four entries at a time
(independent sums, each in the order of its products), so it is the same floats as one
entry at a time.

``task_errors`` writes the task errors of one tick (CoM; each foot's log6 in its sole
frame; the pelvis' and the torso's log3 to the upright target), the logarithms from
``walking_control.pose_kernels``.

``task_norms`` gives the per-task norms of the errors and of the linearized residuals
``A x − e`` (the log's ``qp_*_err`` / ``qp_res_*``) and ``A x`` (the CoM's first-order
prediction).

``frame_rows`` writes the task frames' rows of the task matrix from the joint Jacobians
(world frame, ``pinocchio.computeJointJacobians``' ``data.J``): a frame's LOCAL
Jacobian (what ``pinocchio.getFrameJacobian(..., LOCAL)`` gives), ω_f = Rᵀ ω and
v_f = Rᵀ (v + ω × p) for each column (v, ω) of a joint that supports the frame, zero
for the others; the feet take all six rows, the pelvis and the torso their angular ones.

``qp_tick`` is one tick in one call (what ``WholeBodyQP.step`` runs): ``frame_rows``,
``task_errors``, the per-row gains, ``assemble_and_solve`` and, when its minimizer is
inside the box (the QP's solution), ``task_norms`` of it.
"""

from __future__ import annotations

import math

import numpy as np

from walking_control.jit import compiled
from walking_control.pose_kernels import log3, log6

__all__ = ["frame_rows", "task_errors", "assemble_and_solve", "task_norms", "qp_tick"]


def _task_errors(e, com_ref, com, MR, SR, ML, SL, MP, MT, R_up) -> int:
    """e[0:3] = com_ref − com; e[3:9], e[9:15] = log6(X_sole⁻¹ X_target) of the right and
    left foot; e[15:18], e[18:21] = log3(R_frameᵀ R_up) of the pelvis and the torso.
    MR, SR, ML, SL, MP, MT (4, 4): the homogeneous poses (world) of the right sole, its
    target, the left sole, its target, the pelvis and the torso. Returns a bit mask of the tasks left
    unwritten because their rotation is beyond π/2 (bit 0: right, 1: left, 2: pelvis,
    3: torso; ``pose_kernels``)."""
    for k in range(3):
        e[k] = com_ref[k] - com[k]
    missed = 0
    R = np.empty((3, 3))
    p = np.empty(3)
    for f in range(2):
        M, S = (MR, SR) if f == 0 else (ML, SL)
        for i in range(3):  # M⁻¹ S = (Rᵀ R_S, Rᵀ (p_S − p))
            for j in range(3):
                R[i, j] = M[0, i] * S[0, j] + M[1, i] * S[1, j] + M[2, i] * S[2, j]
            p[i] = M[0, i] * (S[0, 3] - M[0, 3]) + M[1, i] * (S[1, 3] - M[1, 3]) + M[2, i] * (S[2, 3] - M[2, 3])
        if not log6(R, p, e[3 + 6 * f : 9 + 6 * f]):
            missed |= 1 << f
    for f in range(2):
        M = MP if f == 0 else MT
        for i in range(3):
            for j in range(3):
                R[i, j] = M[0, i] * R_up[0, j] + M[1, i] * R_up[1, j] + M[2, i] * R_up[2, j]
        ok, _ = log3(R, e[15 + 3 * f : 18 + 3 * f])
        if not ok:
            missed |= 1 << (2 + f)
    return missed


def _assemble_and_solve(A, sw, e, diag, wk_post, q_post, q, qj_idx, q_lo, q_hi, vdt, lb, ub, H, g, L, x) -> int:
    """H = (W A)ᵀ(W A) + diag(diag), g = −(W A)ᵀ W e − [0, post] (W = diag(sw)) with the
    posture term post = wk_post (q_post − q_j), q_j = q[qj_idx], written into H, g; the
    joints' box lb, ub (from index 6) = clip(q_lo − q_j, −vdt, vdt), clip(q_hi − q_j, −vdt,
    vdt); x = −H⁻¹ g by Cholesky (L: workspace). Returns −1 if some task error e is not
    finite (nothing done), else 1 if lb ≤ x ≤ ub (then x is finite), else 0."""
    m, n = A.shape
    for k in range(m):
        if not math.isfinite(e[k]):
            return -1
    n_post = qj_idx.shape[0]
    for i in range(n_post):
        qj = q[qj_idx[i]]
        lo = q_lo[i] - qj
        hi = q_hi[i] - qj
        lb[6 + i] = min(max(lo, -vdt[i]), vdt[i])
        ub[6 + i] = min(max(hi, -vdt[i]), vdt[i])
    # the weighted rows, transposed so that each sum runs along a contiguous row: the
    # same products in the same order as (A[k, i] sw[k]) (A[k, j] sw[k]) summed over k
    WT = np.empty((n, m))
    we = np.empty(m)
    for k in range(m):
        we[k] = e[k] * sw[k]
        for i in range(n):
            WT[i, k] = A[k, i] * sw[k]
    rows = np.empty(m, dtype=np.int64)
    for i in range(n):
        gi = 0.0
        for k in range(m):
            gi += WT[i, k] * we[k]
        g[i] = -gi
        # the sums of row i over the tasks where column i is not zero (a leg's joint is
        # zero in the other foot's rows): a product with an exact zero adds nothing, so
        # skipping it leaves each sum the same floats, in k order
        nr = 0
        for k in range(m):
            if WT[i, k] != 0.0:
                rows[nr] = k
                nr += 1
        # four entries of row i at a time: four independent sums, each in k order
        j = 0
        while j + 3 <= i:
            s0 = s1 = s2 = s3 = 0.0
            for r in range(nr):
                k = rows[r]
                w = WT[i, k]
                s0 += w * WT[j, k]
                s1 += w * WT[j + 1, k]
                s2 += w * WT[j + 2, k]
                s3 += w * WT[j + 3, k]
            H[i, j] = H[j, i] = s0
            H[i, j + 1] = H[j + 1, i] = s1
            H[i, j + 2] = H[j + 2, i] = s2
            H[i, j + 3] = H[j + 3, i] = s3
            j += 4
        while j <= i:
            s = 0.0
            for r in range(nr):
                k = rows[r]
                s += WT[i, k] * WT[j, k]
            H[i, j] = H[j, i] = s
            j += 1
        H[i, i] += diag[i]
    for i in range(n_post):
        g[n - n_post + i] -= wk_post * (q_post[i] - q[qj_idx[i]])
    # Cholesky H = L Lᵀ (lower), then L y = −g, Lᵀ x = y
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return 0  # not positive definite (non-finite input): let the solver decide
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = H[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    for i in range(n):
        s = -g[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    for i in range(n):
        if not (lb[i] <= x[i] <= ub[i]):
            return 0
    return 1


def _task_norms(A, x, e, starts, err, res, ax) -> None:
    """err[b] = ‖e_b‖, res[b] = ‖(A x − e)_b‖ over the row blocks starting at ``starts``;
    ax (m,) = A x."""
    m, n = A.shape
    nb = starts.shape[0]
    for b in range(nb):
        err[b] = 0.0
        res[b] = 0.0
    b = 0
    for k in range(m):
        while b + 1 < nb and k >= starts[b + 1]:
            b += 1
        a = 0.0
        for i in range(n):
            a += A[k, i] * x[i]
        ax[k] = a
        r = a - e[k]
        err[b] += e[k] * e[k]
        res[b] += r * r
    for b in range(nb):
        err[b] = math.sqrt(err[b])
        res[b] = math.sqrt(res[b])


def _frame_rows(J, MR, ML, MP, MT, cols, A) -> None:
    """A[3:9], A[9:15] = the LOCAL Jacobians of the right and left sole frames (poses MR,
    ML (4, 4), world), A[15:18], A[18:21] = the angular rows of the pelvis' and the
    torso's (MP, MT), from J (6, n) = [v; ω] of each column in the world frame; cols (4, n):
    1 where the column's joint supports the frame (right, left, pelvis, torso), else 0."""
    n = J.shape[1]
    for f in range(4):
        M = MR if f == 0 else (ML if f == 1 else (MP if f == 2 else MT))
        r0 = 3 + 6 * f if f < 2 else 15 + 3 * (f - 2)
        p0, p1, p2 = M[0, 3], M[1, 3], M[2, 3]
        for j in range(n):
            if cols[f, j] == 0:
                for r in range(6 if f < 2 else 3):
                    A[r0 + r, j] = 0.0
                continue
            w0, w1, w2 = J[3, j], J[4, j], J[5, j]
            if f < 2:  # v + ω × p, then Rᵀ
                u0 = J[0, j] + (w1 * p2 - w2 * p1)
                u1 = J[1, j] + (w2 * p0 - w0 * p2)
                u2 = J[2, j] + (w0 * p1 - w1 * p0)
                for r in range(3):
                    A[r0 + r, j] = M[0, r] * u0 + M[1, r] * u1 + M[2, r] * u2
                    A[r0 + 3 + r, j] = M[0, r] * w0 + M[1, r] * w1 + M[2, r] * w2
            else:
                for r in range(3):
                    A[r0 + r, j] = M[0, r] * w0 + M[1, r] * w1 + M[2, r] * w2


def _qp_tick(
    J, cols, e, com_ref, com, MR, SR, ML, SL, MP, MT, R_up, k_rows, scale_e, A, sw, diag, wk_post, q_post, q,
    qj_idx, q_lo, q_hi, vdt, lb, ub, H, g, L, x, starts, err, res, ax,
):  # fmt: skip
    """``frame_rows`` of J, cols into A (its CoM rows A[0:3] given); ``task_errors`` into e
    (the task frames' poses and targets as there); if it missed none, e *= k_rows (when
    ``scale_e``), ``assemble_and_solve`` and, if its minimizer is inside the box,
    ``task_norms`` of it into err, res, ax. Returns (missed, code): the ``task_errors``
    bit mask (not 0: nothing was solved, code 0) and the ``assemble_and_solve`` code."""
    frame_rows(J, MR, ML, MP, MT, cols, A)
    missed = task_errors(e, com_ref, com, MR, SR, ML, SL, MP, MT, R_up)
    if missed:
        return missed, 0
    if scale_e:
        for k in range(e.shape[0]):
            e[k] *= k_rows[k]
    code = assemble_and_solve(A, sw, e, diag, wk_post, q_post, q, qj_idx, q_lo, q_hi, vdt, lb, ub, H, g, L, x)
    if code == 1:
        task_norms(A, x, e, starts, err, res, ax)
    return 0, code


frame_rows = compiled(_frame_rows)
task_errors = compiled(_task_errors)
assemble_and_solve = compiled(_assemble_and_solve)
task_norms = compiled(_task_norms)
qp_tick = compiled(_qp_tick)
