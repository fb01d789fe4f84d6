"""Compiled kernels of the whole-body QP (``walking_control.wbc``); numba,
``walking_control.jit``.

``assemble_and_solve`` builds the QP of one tick from the weighted task rows and solves
it *without* its box constraints by Cholesky; it reports whether that minimizer lies
inside the box (or that a task error is not finite). The QP is strictly convex (the damping/posture diagonal is > 0), so a
minimizer of the unconstrained problem that satisfies the bounds is the constrained
minimizer too (its KKT conditions hold with zero multipliers); only otherwise does the
caller hand the same (H, g, box) to ProxSuite.

``task_norms`` gives the per-task norms of the errors and of the linearized residuals
``A x − e`` (the log's ``qp_*_err`` / ``qp_res_*``), computed only when asked.
"""

from __future__ import annotations

import math

from walking_control.jit import compiled

__all__ = ["assemble_and_solve", "task_norms"]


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
    for i in range(n):
        gi = 0.0
        for k in range(m):
            gi += A[k, i] * sw[k] * (e[k] * sw[k])
        g[i] = -gi
        for j in range(i + 1):
            s = 0.0
            for k in range(m):
                s += (A[k, i] * sw[k]) * (A[k, j] * sw[k])
            H[i, j] = s
            H[j, i] = s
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


def _task_norms(A, x, e, starts, err, res) -> None:
    """err[b] = ‖e_b‖, res[b] = ‖(A x − e)_b‖ over the row blocks starting at ``starts``."""
    m, n = A.shape
    nb = starts.shape[0]
    for b in range(nb):
        err[b] = 0.0
        res[b] = 0.0
    b = 0
    for k in range(m):
        while b + 1 < nb and k >= starts[b + 1]:
            b += 1
        r = -e[k]
        for i in range(n):
            r += A[k, i] * x[i]
        err[b] += e[k] * e[k]
        res[b] += r * r
    for b in range(nb):
        err[b] = math.sqrt(err[b])
        res[b] = math.sqrt(res[b])


assemble_and_solve = compiled(_assemble_and_solve)
task_norms = compiled(_task_norms)
