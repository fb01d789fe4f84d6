"""The linear algebra of the contact FEM (``sole_fem.contact``): the sparse LU of the
free-DOF tangent, the refined solve on a nearby factorization, the FE seen through
hanging-node constraints, and the plate's 6×6 tangent at a converged state."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse.linalg as spla

from .geometry import rotation, skew_rows
from .hyperelastic import HexFE

if TYPE_CHECKING:
    from .contact import SoleContact
    from .contact_result import ContactResult

__all__ = ["factorize", "refined_solve", "ConstrainedFE", "plate_tangent"]


def factorize(A):
    """Sparse LU of the (symmetric) free-DOF tangent ``A`` (SuperLU, minimum-degree
    ordering on A + Aᵀ, diagonal pivots)."""
    return spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))


def refined_solve(A, lu, B, rtol: float = 1e-14, max_iter: int = 12):
    """X = A⁻¹ B by iterative refinement on the factorization ``lu`` of a nearby
    matrix (the previous Newton iterate's tangent: it converges by the relative change
    of the tangent per sweep); None if it does not reach ``rtol`` (relative residual)
    in ``max_iter`` sweeps."""
    X = lu.solve(B)
    nb = np.linalg.norm(B)
    for _ in range(max_iter):
        R = B - A @ X
        if np.linalg.norm(R) <= rtol * nb:
            return X
        X = X + lu.solve(R)
    return None


class ConstrainedFE:
    """:class:`sole_fem.hyperelastic.HexFE` seen on the independent DOFs ū of a mesh
    with hanging nodes (u = T ū): forces Tᵀ f, tangent Tᵀ K T."""

    def __init__(self, fe: HexFE, T):
        self.full = fe
        self.T = T.tocsr()
        self.Tt = self.T.T.tocsr()
        self.conn = fe.conn
        self.ndof = self.T.shape[1]
        self.n_nodes = self.ndof // 3

    def force_and_tangent(self, u, law):
        f, K = self.full.force_and_tangent(self.T @ u, law)
        return self.Tt @ f, (self.Tt @ K @ self.T).tocsr()

    def internal_force(self, u, law):
        return self.Tt @ self.full.internal_force(self.T @ u, law)

    def min_detF(self, u) -> float:
        return self.full.min_detF(self.T @ u)


def plate_tangent(sc: SoleContact, res: ContactResult) -> np.ndarray:
    """6×6 tangent ∂Q/∂δ of the generalized internal plate force Q = −w_world
    (rest axes, moment at the plate origin p) at the converged state ``res``, with
    its contact set held fixed: Schur complement of the free DOFs, plus the
    geometric term of the moment arms (neo-Hookean variant).  N/m, N/rad, N·m/m,
    N·m/rad."""
    fe = sc.fe
    q = res.delta
    lu_prev = free_prev = None
    if res._state is not None:
        f, K, free_prev, lu_prev = res._state
    else:
        f, K = fe.force_and_tangent(res.u, sc.law)
    act = np.flatnonzero(res.active)
    fixed = np.zeros(fe.ndof, bool)
    fixed[sc.top_dofs] = True
    fixed[sc.bot_dofs[act].ravel()] = True
    free = np.flatnonzero(~fixed)
    T = sc._plate_map(q)
    Kft = K[free][:, sc.top_dofs] @ T
    Ktt = T.T @ (K[sc.top_dofs][:, sc.top_dofs] @ T)
    Kff = K[free][:, free]
    if lu_prev is not None and free_prev is not None and np.array_equal(free, free_prev):
        X = refined_solve(Kff, lu_prev, Kft)
    else:
        X = None
    if X is None:
        X = factorize(Kff).solve(Kft)
    S = Ktt - Kft.T @ X
    if sc.model == "neo_hookean":
        ft = f[sc.top_dofs].reshape(-1, 3)
        r = sc.X[sc.top] @ rotation(q[3:]).T
        S[3:, 3:] += np.einsum("aij,ajk->ik", skew_rows(ft), skew_rows(r))
    return S
