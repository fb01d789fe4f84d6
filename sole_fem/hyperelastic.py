"""Large-deformation (total Lagrangian) FEM of the foam: compressible neo-Hookean.

Strain energy per unit reference volume (F = I + ∇u, J = det F, I1 = tr FᵀF):

    W(F) = μ/2 (I1 − 3) − μ ln J + λ/2 (ln J)²

with the Lamé parameters μ, λ of the foam's small-strain E, ν (so the model agrees
with linear elasticity to first order).  First Piola–Kirchhoff stress and tangent:

    P = μ (F − F⁻ᵀ) + λ ln J F⁻ᵀ
    A_iJkL = ∂P_iJ/∂F_kL = μ δ_ik δ_JL + (μ − λ ln J) F⁻¹_Li F⁻¹_Jk + λ F⁻¹_Ji F⁻¹_Lk

The small-strain linear-elastic law (P = σ(ε), constant tangent C) is available with
the same interface, so that the contact solver has a linear and a neo-Hookean
variant.

Assembly: the quadrature data (shape-function gradients ∂N_a/∂X at the 2×2×2 Gauss
points and the weights ``dx``) come from a scikit-fem ``CellBasis``; the element
residuals and tangents of the two laws here are computed by a numba-compiled loop over
elements and quadrature points (:mod:`sole_fem.hyperelastic_kernels`: F, its cofactor,
P and A per point, then the 24×24 element matrix; ~7× faster than the vectorised
``numpy.einsum`` contraction, which remains for other laws and when numba is
missing); the element matrices are summed into a CSR pattern built once.  :func:`skfem_forms` gives the same residual/tangent as
scikit-fem forms, used by the tests to check this assembly.  DOFs are interleaved x,
y, z per node.

:func:`solve_dirichlet` is a plain Newton solver with load stepping for prescribed
displacements (used by the tests and as a building block); the sole-on-ground
problem is in :mod:`sole_fem.contact`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import skfem

from .hyperelastic_kernels import detf_kernel as _detf_kernel
from .hyperelastic_kernels import fe_kernel as _fe_kernel
from .material import Material

__all__ = ["HexFE", "NeoHookean", "LinearElastic", "law_for", "skfem_forms", "solve_dirichlet"]

_I3 = np.eye(3)


class LinearElastic:
    """Small-strain law: P = σ = λ tr(ε) I + 2 μ ε, ε = sym(F − I) (Pa)."""

    name = "linear"

    def __init__(self, mu: float, lam: float):
        self.mu, self.lam = float(mu), float(lam)
        d = _I3
        self.C = self.lam * np.einsum("ij,kl->ijkl", d, d) + self.mu * (
            np.einsum("ik,jl->ijkl", d, d) + np.einsum("il,jk->ijkl", d, d)
        )

    def energy(self, F):
        eps = 0.5 * (F + np.swapaxes(F, -1, -2)) - _I3
        tr = np.trace(eps, axis1=-2, axis2=-1)
        return 0.5 * self.lam * tr**2 + self.mu * np.sum(eps * eps, axis=(-2, -1))

    def stress_tangent(self, F):
        eps = 0.5 * (F + np.swapaxes(F, -1, -2)) - _I3
        tr = np.trace(eps, axis1=-2, axis2=-1)
        P = self.lam * tr[..., None, None] * _I3 + 2 * self.mu * eps
        A = np.broadcast_to(self.C, F.shape[:-2] + (3, 3, 3, 3))
        return P, A


class NeoHookean:
    """Compressible neo-Hookean law (see module docstring), μ, λ in Pa."""

    name = "neo_hookean"

    def __init__(self, mu: float, lam: float):
        self.mu, self.lam = float(mu), float(lam)

    def energy(self, F):
        J = np.linalg.det(F)
        if np.any(J <= 0):
            raise FloatingPointError("inverted element (det F <= 0)")
        lnJ = np.log(J)
        I1 = np.sum(F * F, axis=(-2, -1))
        return 0.5 * self.mu * (I1 - 3) - self.mu * lnJ + 0.5 * self.lam * lnJ**2

    def stress_tangent(self, F):
        J = np.linalg.det(F)
        if np.any(J <= 0):
            raise FloatingPointError("inverted element (det F <= 0)")
        lnJ = np.log(J)
        Fi = np.linalg.inv(F)  # Fi[..., J, i] = F⁻¹_Ji
        FiT = np.swapaxes(Fi, -1, -2)  # F⁻ᵀ_iJ
        P = self.mu * (F - FiT) + (self.lam * lnJ)[..., None, None] * FiT
        mu, lam = self.mu, self.lam
        A = (
            mu * np.einsum("ik,JL->iJkL", _I3, _I3)[None]
            + (mu - lam * lnJ)[..., None, None, None, None] * np.einsum("...Li,...Jk->...iJkL", Fi, Fi)
            + lam * np.einsum("...Ji,...Lk->...iJkL", Fi, Fi)
        )
        return P, A


def law_for(material: Material, model: str | None = None):
    """The constitutive law object of ``material`` (``model`` overrides
    ``material.model``: ``"linear"`` or ``"neo_hookean"``)."""
    if not isinstance(material, Material):
        raise ValueError(f"material must be a sole_fem.material.Material, got {type(material).__name__}")
    model = model or material.model
    if model == "linear":
        return LinearElastic(material.lame_mu, material.lame_lambda)
    if model == "neo_hookean":
        return NeoHookean(material.lame_mu, material.lame_lambda)
    raise ValueError(f"constitutive model must be 'linear' or 'neo_hookean', got {model!r}")


class HexFE:
    """Vectorised trilinear-hex assembly of internal forces and tangent stiffness.

    ``mesh``: ``skfem.MeshHex`` (m).  Quadrature: 2×2×2 Gauss points
    (``intorder=3`` in scikit-fem), the rule the linear FEM uses too.
    """

    def __init__(self, mesh, intorder: int = 3):
        if not isinstance(mesh, skfem.MeshHex):
            raise ValueError(f"HexFE needs a skfem.MeshHex, got {type(mesh).__name__}")
        self.mesh = mesh
        sb = skfem.Basis(mesh, skfem.ElementHex1(), intorder=intorder)
        self.conn = np.asarray(sb.element_dofs.T)  # (nel, 8) node ids
        nb = self.conn.shape[1]
        # dN[e, q, a, J] = ∂N_a/∂X_J
        self.dN = np.stack([sb.basis[a][0].grad for a in range(nb)], axis=0).transpose(2, 3, 0, 1).copy()
        self.w = np.asarray(sb.dx)  # (nel, nq) weights × det
        self.n_nodes = mesh.p.shape[1]
        self.ndof = 3 * self.n_nodes
        edofs = (3 * self.conn[:, :, None] + np.arange(3)).reshape(len(self.conn), -1)  # (nel, 24)
        self.edofs = edofs
        self._pattern, self._slot = _csr_pattern(self.conn, self.n_nodes)
        self._nnz = int(self._pattern.indices.size)
        self._conn = np.ascontiguousarray(self.conn, dtype=np.int64)
        self._dNc = np.ascontiguousarray(self.dN)
        self._wc = np.ascontiguousarray(self.w)

    def _compiled(self, law):
        """Model code of ``law`` for the compiled kernel (None: use numpy)."""
        if _fe_kernel is None:
            return None
        if isinstance(law, NeoHookean):
            return 1
        if isinstance(law, LinearElastic):
            return 0
        return None

    def _run_kernel(self, u, law, model, want_K):
        nel = len(self.conn)
        fe = np.empty((nel, 24))
        Ke = np.empty((nel, 24, 24) if want_K else (1, 24, 24))
        U = np.ascontiguousarray(np.asarray(u, dtype=float).reshape(-1, 3))
        bad = _fe_kernel(U, self._conn, self._dNc, self._wc, model, law.mu, law.lam, want_K, fe, Ke)
        if bad:
            raise FloatingPointError("inverted element (det F <= 0)")
        return fe, Ke

    def _matrix(self, Ke) -> sp.csr_matrix:
        data = np.bincount(self._slot, weights=Ke.reshape(-1), minlength=self._nnz)
        return sp.csr_matrix((data, self._pattern.indices, self._pattern.indptr), shape=(self.ndof, self.ndof))

    def deformation_gradient(self, u) -> np.ndarray:
        """F (nel, nq, 3, 3) of the nodal displacement vector u (3n,)."""
        ue = u.reshape(-1, 3)[self.conn]  # (nel, 8, 3)
        return _I3 + np.einsum("eai,eqaJ->eqiJ", ue, self.dN)

    def energy(self, u, law) -> float:
        """Total strain energy (J)."""
        return float(np.sum(law.energy(self.deformation_gradient(u)) * self.w))

    def internal_force(self, u, law) -> np.ndarray:
        """f = ∂Π/∂u (3n,), N."""
        model = self._compiled(law)
        if model is not None:
            return self._scatter_vec(self._run_kernel(u, law, model, False)[0])
        P, _ = law.stress_tangent(self.deformation_gradient(u))
        return self._scatter_vec(np.einsum("eqiJ,eqaJ,eq->eai", P, self.dN, self.w))

    def force_and_tangent(self, u, law):
        """(f (3n,), K (3n × 3n CSR)) at u."""
        model = self._compiled(law)
        if model is not None:
            fe, Ke = self._run_kernel(u, law, model, True)
            return self._scatter_vec(fe), self._matrix(Ke)
        return self.force_and_tangent_numpy(u, law)

    def force_and_tangent_numpy(self, u, law):
        """:meth:`force_and_tangent` by the vectorised numpy contraction (any law with
        ``stress_tangent``; the reference for the compiled kernel)."""
        F = self.deformation_gradient(u)
        P, A = law.stress_tangent(F)
        fe = np.einsum("eqiJ,eqaJ,eq->eai", P, self.dN, self.w)
        wdN = self.dN * self.w[..., None, None]
        AB = np.einsum("eqiJkL,eqbL->eqiJkb", A, self.dN)
        Ke = np.einsum("eqaJ,eqiJkb->eaibk", wdN, AB)  # (nel, 8, 3, 8, 3)
        return self._scatter_vec(fe), self._matrix(Ke)

    def _scatter_vec(self, fe):
        return np.bincount(self.edofs.ravel(), weights=fe.reshape(len(fe), -1).ravel(), minlength=self.ndof)

    def min_detF(self, u) -> float:
        """Smallest det F over all quadrature points at u."""
        if _detf_kernel is not None:
            U = np.ascontiguousarray(np.asarray(u, dtype=float).reshape(-1, 3))
            return float(_detf_kernel(U, self._conn, self._dNc))
        return float(np.min(np.linalg.det(self.deformation_gradient(u))))


def _csr_pattern(conn: np.ndarray, n_nodes: int):
    """CSR pattern of the 3-DOF-per-node matrix of elements ``conn`` (nel, nloc) and
    the slot in its data array of every element-matrix entry (e, 3 a + i, 3 b + k),
    in that (row-major) order. Built on the node graph (nel·nloc² node pairs; each
    node pair is a 3×3 block whose rows are contiguous within their CSR rows)."""
    nel, nloc = conn.shape
    A = np.repeat(conn, nloc, axis=1).ravel().astype(np.int64)  # (e, a, b) -> node of a
    B = np.tile(conn, (1, nloc)).ravel().astype(np.int64)
    keys = A * n_nodes + B
    ukeys = np.unique(np.sort(keys))  # sorted input: unique by a linear pass
    nslot = np.searchsorted(ukeys, keys)
    ua, ub = ukeys // n_nodes, ukeys % n_nodes
    deg = np.bincount(ua, minlength=n_nodes)
    nptr = np.zeros(n_nodes + 1, dtype=np.int64)
    np.cumsum(deg, out=nptr[1:])
    # DOF row 3 A + i starts at 9 nptr[A] + 3 i deg(A); node pair (A, B) of rank r in
    # node row A puts DOF column 3 B + k at that start + 3 r + k
    i3 = np.arange(3)
    rows_start = (9 * nptr[:-1, None] + 3 * i3[None, :] * deg[:, None]).ravel()  # (3 n,)
    indptr = np.append(rows_start, 9 * nptr[-1])
    rank = np.arange(ukeys.size) - nptr[ua]
    pos = (
        9 * nptr[ua][:, None, None]
        + 3 * i3[None, :, None] * deg[ua][:, None, None]
        + 3 * rank[:, None, None]
        + i3[None, None, :]
    )  # (pairs, i, k)
    indices = np.empty(9 * ukeys.size, dtype=np.int64)
    indices[pos.ravel()] = np.broadcast_to(3 * ub[:, None, None] + i3[None, None, :], pos.shape).ravel()
    ndof = 3 * n_nodes
    pattern = sp.csr_matrix((np.zeros(indices.size), indices, indptr), shape=(ndof, ndof))
    # element entries (e, a, i, b, k): 9 nptr[A] + 3 i deg(A) + 3 rank(A, B) + k
    ea = rank[nslot].reshape(nel, nloc, nloc)  # rank of node b of e in the row of node a
    An = conn.astype(np.int64)  # (e, a)
    slot = (
        (9 * nptr[An])[:, :, None, None, None]
        + 3 * i3[None, None, :, None, None] * deg[An][:, :, None, None, None]
        + 3 * ea[:, :, None, :, None]
        + i3[None, None, None, None, :]
    )
    return pattern, slot.reshape(-1)


def skfem_forms(mu: float, lam: float):
    """The neo-Hookean residual and tangent as scikit-fem forms (reference
    implementation; slower than :class:`HexFE`).  Returns ``(residual, tangent)``:
    a ``LinearForm`` and a ``BilinearForm`` taking the current displacement as the
    field ``w['u']`` (``basis.interpolate(u)``)."""
    from skfem import BilinearForm, LinearForm
    from skfem.helpers import ddot, det, grad, inv, transpose

    def _F(w):
        return grad(w["u"]) + np.eye(3)[:, :, None, None]

    @LinearForm
    def residual(v, w):
        F = _F(w)
        J = det(F)
        FiT = transpose(inv(F))
        P = mu * (F - FiT) + lam * np.log(J) * FiT
        return ddot(P, grad(v))

    @BilinearForm
    def tangent(du, v, w):
        F = _F(w)
        J = det(F)
        Fi = inv(F)
        FiT = transpose(Fi)
        G = grad(du)
        # A : G = μ G + (μ − λ ln J) F⁻ᵀ Gᵀ F⁻ᵀ + λ (F⁻ᵀ : G) F⁻ᵀ
        FiTGT = np.einsum("ij...,kj...->ik...", FiT, G)  # F⁻ᵀ Gᵀ
        term2 = np.einsum("ij...,jk...->ik...", FiTGT, FiT)
        AG = mu * G + (mu - lam * np.log(J)) * term2 + lam * ddot(FiT, G) * FiT
        return ddot(AG, grad(v))

    return residual, tangent


@dataclass
class NewtonResult:
    u: np.ndarray
    iterations: int
    residual: float


def solve_dirichlet(
    fe: HexFE, law, fixed_dofs, fixed_values, n_steps: int = 1, tol: float = 1e-10, max_iter: int = 30
) -> NewtonResult:
    """Newton with load stepping: find u with u[fixed] = fixed_values (m) and zero
    internal force on every other DOF.  ``tol``: relative residual (to the reaction
    norm).  Raises ``ValueError`` on bad input, ``RuntimeError`` if Newton fails."""
    fixed_dofs = np.asarray(fixed_dofs, dtype=int)
    fixed_values = np.asarray(fixed_values, dtype=float)
    if fixed_dofs.shape != fixed_values.shape:
        raise ValueError("fixed_dofs and fixed_values must have the same shape")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    free = np.setdiff1d(np.arange(fe.ndof), fixed_dofs)
    u = np.zeros(fe.ndof)
    it_total = 0
    res = 0.0
    for step in range(1, n_steps + 1):
        u[fixed_dofs] = fixed_values * step / n_steps
        for _ in range(max_iter):
            f, K = fe.force_and_tangent(u, law)
            scale = max(float(np.linalg.norm(f[fixed_dofs])), 1e-12)
            res = float(np.linalg.norm(f[free])) / scale
            if res < tol:
                break
            du = spla.splu(K[free][:, free].tocsc()).solve(-f[free])
            u[free] += du
            it_total += 1
        else:
            raise RuntimeError(f"Newton did not converge in {max_iter} iterations (residual {res:.3g})")
    return NewtonResult(u=u, iterations=it_total, residual=res)
