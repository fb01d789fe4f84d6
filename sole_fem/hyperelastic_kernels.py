"""The compiled element loops of ``sole_fem.hyperelastic.HexFE``.

Element residuals and tangents of the neo-Hookean and the small-strain linear law,
computed by a loop over elements and quadrature points (F, its cofactor, P and A per
point, then the 24×24 element matrix; ~7× faster than the vectorised ``numpy.einsum``
contraction of ``HexFE.force_and_tangent_numpy``, which remains for other laws and
when numba is missing), and the smallest det F. ``fe_kernel`` / ``detf_kernel`` are
the numba-compiled functions, None when numba cannot be imported;
``tests/test_hyperelastic_kernels.py`` compares them with the numpy contraction.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fe_kernel", "detf_kernel", "fe_kernel_py", "detf_kernel_py"]


def fe_kernel_py(U, conn, dN, w, model, mu, lam, want_K, fe_out, Ke_out):
    """Element forces fe_out (nel, 24) and, if ``want_K``, tangents Ke_out (nel, 24, 24)
    (local DOF 3 a + i) of the neo-Hookean (model 1) or small-strain linear (model 0)
    law; returns 1 if an element is inverted (det F <= 0, neo-Hookean), else 0."""
    nel, nq = w.shape
    F = np.empty((3, 3))
    Hd = np.empty((3, 3))
    C = np.empty((3, 3))
    P = np.empty((3, 3))
    A = np.empty((3, 3, 3, 3))
    GA = np.empty((8, 3, 3, 3))
    for e in range(nel):
        for x in range(24):
            fe_out[e, x] = 0.0
        if want_K:
            for x in range(24):
                for y in range(24):
                    Ke_out[e, x, y] = 0.0
        for q in range(nq):
            for i in range(3):
                for J in range(3):
                    s = 0.0
                    for a in range(8):
                        s += U[conn[e, a], i] * dN[e, q, a, J]
                    Hd[i, J] = s  # ∇u, kept apart from I (no cancellation at tiny strains)
                    F[i, J] = s + (1.0 if i == J else 0.0)
            wq = w[e, q]
            if model == 1:
                # F⁻ᵀ = cof(F) / det F
                C[0, 0] = F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1]
                C[0, 1] = F[1, 2] * F[2, 0] - F[1, 0] * F[2, 2]
                C[0, 2] = F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0]
                C[1, 0] = F[0, 2] * F[2, 1] - F[0, 1] * F[2, 2]
                C[1, 1] = F[0, 0] * F[2, 2] - F[0, 2] * F[2, 0]
                C[1, 2] = F[0, 1] * F[2, 0] - F[0, 0] * F[2, 1]
                C[2, 0] = F[0, 1] * F[1, 2] - F[0, 2] * F[1, 1]
                C[2, 1] = F[0, 2] * F[1, 0] - F[0, 0] * F[1, 2]
                C[2, 2] = F[0, 0] * F[1, 1] - F[0, 1] * F[1, 0]
                # J - 1 = tr H + ((tr H)² - tr H²)/2 + det H, ln J = log1p(J - 1)
                trH = Hd[0, 0] + Hd[1, 1] + Hd[2, 2]
                trH2 = 0.0
                for i in range(3):
                    for J in range(3):
                        trH2 += Hd[i, J] * Hd[J, i]
                detH = (
                    Hd[0, 0] * (Hd[1, 1] * Hd[2, 2] - Hd[1, 2] * Hd[2, 1])
                    - Hd[0, 1] * (Hd[1, 0] * Hd[2, 2] - Hd[1, 2] * Hd[2, 0])
                    + Hd[0, 2] * (Hd[1, 0] * Hd[2, 1] - Hd[1, 1] * Hd[2, 0])
                )
                jm1 = trH + 0.5 * (trH * trH - trH2) + detH
                d = 1.0 + jm1
                if not d > 0.0:
                    return 1
                lnJ = np.log1p(jm1)
                for i in range(3):
                    for J in range(3):
                        C[i, J] /= d
                # F - F⁻ᵀ = H + F⁻ᵀ Hᵀ
                for i in range(3):
                    for J in range(3):
                        s = Hd[i, J]
                        for k in range(3):
                            s += C[i, k] * Hd[J, k]
                        P[i, J] = mu * s + lam * lnJ * C[i, J]
                if want_K:
                    c2 = mu - lam * lnJ
                    for i in range(3):
                        for J in range(3):
                            for k in range(3):
                                for L in range(3):
                                    v = c2 * C[i, L] * C[k, J] + lam * C[i, J] * C[k, L]
                                    if i == k and J == L:
                                        v += mu
                                    A[i, J, k, L] = v * wq
            else:
                tr = Hd[0, 0] + Hd[1, 1] + Hd[2, 2]
                for i in range(3):
                    for J in range(3):
                        eps = 0.5 * (Hd[i, J] + Hd[J, i])
                        P[i, J] = 2.0 * mu * eps + (lam * tr if i == J else 0.0)
                if want_K:
                    for i in range(3):
                        for J in range(3):
                            for k in range(3):
                                for L in range(3):
                                    v = 0.0
                                    if i == J and k == L:
                                        v += lam
                                    if i == k and J == L:
                                        v += mu
                                    if i == L and J == k:
                                        v += mu
                                    A[i, J, k, L] = v * wq
            for a in range(8):
                for i in range(3):
                    s = 0.0
                    for J in range(3):
                        s += P[i, J] * dN[e, q, a, J]
                    fe_out[e, 3 * a + i] += wq * s
            if want_K:
                for a in range(8):
                    for i in range(3):
                        for k in range(3):
                            for L in range(3):
                                s = 0.0
                                for J in range(3):
                                    s += dN[e, q, a, J] * A[i, J, k, L]
                                GA[a, i, k, L] = s
                for a in range(8):
                    for i in range(3):
                        for b in range(8):
                            for k in range(3):
                                s = 0.0
                                for L in range(3):
                                    s += GA[a, i, k, L] * dN[e, q, b, L]
                                Ke_out[e, 3 * a + i, 3 * b + k] += s
    return 0


def detf_kernel_py(U, conn, dN):
    """Smallest det F over all elements and quadrature points of the displacement
    ``U`` (n_nodes, 3)."""
    nel, nq = dN.shape[0], dN.shape[1]
    F = np.empty((3, 3))
    out = np.inf
    for e in range(nel):
        for q in range(nq):
            for i in range(3):
                for J in range(3):
                    s = 1.0 if i == J else 0.0
                    for a in range(8):
                        s += U[conn[e, a], i] * dN[e, q, a, J]
                    F[i, J] = s
            d = (
                F[0, 0] * (F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1])
                - F[0, 1] * (F[1, 0] * F[2, 2] - F[1, 2] * F[2, 0])
                + F[0, 2] * (F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0])
            )
            if d < out:
                out = d
    return out


try:  # numba is a declared dependency; without it the numpy contraction is used
    import numba as _numba

    fe_kernel = _numba.njit(cache=True, nogil=True)(fe_kernel_py)
    detf_kernel = _numba.njit(cache=True, nogil=True)(detf_kernel_py)
except Exception:  # pragma: no cover
    fe_kernel = None  # type: ignore[assignment]  # numba absent: the numpy contraction is used
    detf_kernel = None  # type: ignore[assignment]
