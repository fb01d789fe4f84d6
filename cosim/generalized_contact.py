"""The point soles' contact mapped to the robot's generalized coordinates, for the
linearly implicit contact of ``cosim.simulation`` (its module docstring): with the sole
frames' Jacobians J, ``K = Σ Jᵀ K6 J``, ``D = Σ Jᵀ D6 J`` and the force vector of the
``ObjectGenericODE2``. Compiled with numba when it can be imported.
"""

from __future__ import annotations

import numpy as np

__all__ = ["generalized_contact"]


def _generalized_contact_py(J, W, K6, D6, q, v):
    """Map the feet's contact wrenches W (F, 6) and tangents K6, D6 (F, 6, 6) with
    Jacobians J (F, 6, n) to the generalized ``K = Σ Jᵀ K6 J``, ``D = Σ Jᵀ D6 J`` and
    the force vector ``f = Σ Jᵀ W + K q + D v`` of the ObjectGenericODE2."""
    F, _, n = J.shape
    K = np.zeros((n, n))
    D = np.zeros((n, n))
    Q = np.zeros(n)
    A = np.zeros((n, 6))
    B = np.zeros((n, 6))
    for f in range(F):
        for i in range(n):
            for a in range(6):
                Q[i] += J[f, a, i] * W[f, a]
        for i in range(n):
            for b in range(6):
                sa = 0.0
                sb = 0.0
                for a in range(6):
                    sa += J[f, a, i] * K6[f, a, b]
                    sb += J[f, a, i] * D6[f, a, b]
                A[i, b] = sa
                B[i, b] = sb
        for i in range(n):
            if (
                A[i, 0] == 0.0
                and A[i, 1] == 0.0
                and A[i, 2] == 0.0
                and A[i, 3] == 0.0
                and A[i, 4] == 0.0
                and A[i, 5] == 0.0
                and B[i, 0] == 0.0
                and B[i, 1] == 0.0
                and B[i, 2] == 0.0
                and B[i, 3] == 0.0
                and B[i, 4] == 0.0
                and B[i, 5] == 0.0
            ):
                continue
            for j in range(n):
                sk = 0.0
                sd = 0.0
                for b in range(6):
                    sk += A[i, b] * J[f, b, j]
                    sd += B[i, b] * J[f, b, j]
                K[i, j] += sk
                D[i, j] += sd
    fv = Q + K @ q + D @ v
    return K, D, fv


try:  # compiled with numba when available (a declared dependency)
    import numba as _numba

    generalized_contact = _numba.njit(cache=True)(_generalized_contact_py)
except Exception:  # pragma: no cover
    generalized_contact = _generalized_contact_py  # type: ignore[assignment]  # numba absent: the plain function
