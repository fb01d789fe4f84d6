"""Linear (small-strain) FEM of the foam sole with scikit-fem.

- :func:`assemble`: stiffness K and mass M (scipy CSR) on a hex (``MeshHex``) or wedge
  (``MeshWedge1``) mesh, vector trilinear elements, DOFs interleaved x, y, z per node
  (node i has DOFs 3i, 3i+1, 3i+2 — the order Exudyn's ``FEMinterface`` expects).
- :func:`condense_plate`: bottom face bonded to rigid flat ground (Dirichlet), top face
  bonded to a rigid plate; the plate's 6 DoF are kept and everything else is eliminated
  as a block (Schur complement on the interior DOFs, one sparse factorization, 6 right
  hand sides). Returns K6 and the 6 static plate modes.
- :func:`plate_stiffness`: K6 for a material and a mesh (the common entry point).

K6 convention (see ``sole_fem.model``): the wrench applied to the plate, reduced to the
reference point (default: the centre of the top face, the sole-frame origin), per unit
plate displacement q = [t_x, t_y, t_z, θ_x, θ_y, θ_z] (m, rad); a top node at r moves by
t + θ × (r − r_ref).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import skfem
from skfem import BilinearForm
from skfem.helpers import dot
from skfem.models.elasticity import lame_parameters, linear_elasticity

from .material import Material
from .mesh import bottom_nodes, top_nodes

#: Quadrature order for trilinear hexes: 2×2×2 Gauss points give the same K as the
#: default rule (measured) at about 1/9 of the cost; 3 is the smallest order skfem
#: maps to that rule.
HEX_INTORDER = 3


def element_for(mesh) -> skfem.ElementVector:
    """Vector first-order element matching the mesh type."""
    if isinstance(mesh, skfem.MeshHex):
        return skfem.ElementVector(skfem.ElementHex1())
    if isinstance(mesh, skfem.MeshWedge1):
        return skfem.ElementVector(skfem.ElementWedge1())
    raise ValueError(f"unsupported mesh type {type(mesh).__name__}: use MeshHex or MeshWedge1")


def wedge_quadrature(order: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Tensor-product rule on the reference wedge (triangle × [0, 1]), exact to the
    given polynomial order in each factor.

    scikit-fem 12.0.2's own wedge rule combines the triangle points incorrectly (its
    weights sum to 1/4 instead of the reference volume 1/2), so wedge bases are built
    with this rule instead.
    """
    from skfem.quadrature import get_quadrature_line, get_quadrature_tri

    X1, W1 = get_quadrature_line(order)
    X2, W2 = get_quadrature_tri(order)
    n1, n2 = X1.shape[1], X2.shape[1]
    X = np.vstack([np.tile(X2, (1, n1)), np.repeat(X1[0], n2)[None, :]])
    W = np.tile(W2, n1) * np.repeat(W1, n2)
    return X, W


def make_basis(mesh, intorder: int | None = None) -> skfem.CellBasis:
    """Vector basis with the quadrature used throughout ``sole_fem``."""
    if isinstance(mesh, skfem.MeshWedge1):
        return skfem.Basis(mesh, element_for(mesh), quadrature=wedge_quadrature(intorder or 2))
    if intorder is None:
        intorder = HEX_INTORDER
    return skfem.Basis(mesh, element_for(mesh), intorder=intorder)


def _mass_form(rho: float):
    @BilinearForm
    def mass(u, v, w):
        return rho * dot(u, v)

    return mass


@dataclass
class SoleMatrices:
    """Assembled linear FEM of one sole mesh.

    Attributes:
        mesh: the scikit-fem mesh (m).
        basis: unused (None); kept for callers that build their own basis with
            :func:`make_basis`.
        K: (3n, 3n) stiffness, N/m, CSR.
        M: (3n, 3n) consistent mass, kg, CSR (None if not requested).
        top: node indices of the top face (bonded to the plate).
        bottom: node indices of the bottom face (bonded to the ground).
    """

    mesh: skfem.Mesh
    basis: skfem.CellBasis
    K: sp.csr_matrix
    M: sp.csr_matrix | None
    top: np.ndarray
    bottom: np.ndarray

    @property
    def n_nodes(self) -> int:
        return int(self.mesh.p.shape[1])

    @property
    def n_elements(self) -> int:
        return int(self.mesh.t.shape[1])


def scalar_basis(mesh, intorder: int | None = None) -> skfem.CellBasis:
    """Scalar first-order basis with the same quadrature as :func:`make_basis`."""
    if isinstance(mesh, skfem.MeshWedge1):
        return skfem.Basis(mesh, skfem.ElementWedge1(), quadrature=wedge_quadrature(intorder or 2))
    if isinstance(mesh, skfem.MeshHex):
        return skfem.Basis(mesh, skfem.ElementHex1(), intorder=intorder or HEX_INTORDER)
    raise ValueError(f"unsupported mesh type {type(mesh).__name__}: use MeshHex or MeshWedge1")


def _scatter(t: np.ndarray, Ke: np.ndarray, ndof: int) -> sp.csr_matrix:
    """Sum element matrices Ke (nel, 3a, 3a), local DOF 3·a + c, into a global CSR."""
    dofs = (3 * t.T[:, :, None] + np.arange(3)).reshape(t.shape[1], -1)  # (nel, 3a)
    rows = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
    cols = np.tile(dofs, (1, dofs.shape[1])).ravel()
    return sp.csr_matrix((Ke.ravel(), (rows, cols)), shape=(ndof, ndof))


def elasticity_matrices(mesh, material: Material, with_mass: bool = True, intorder: int | None = None):
    """Vectorized assembly of the linear-elastic K and the consistent mass M.

    K_e[(a,i),(b,j)] = ∫ λ ∂_i N_a ∂_j N_b + μ (δ_ij ∇N_a·∇N_b + ∂_j N_a ∂_i N_b) dV,
    M_e[(a,i),(b,j)] = ∫ ρ δ_ij N_a N_b dV, with the scalar shape functions N_a of
    scikit-fem's first-order element; identical to assembling skfem's
    ``linear_elasticity`` form on the vector basis (tested), several times faster.
    """
    sb = scalar_basis(mesh, intorder)
    nloc = len(sb.basis)
    G = np.stack([sb.basis[a][0].grad for a in range(nloc)], axis=0)  # (a, i, e, q)
    dx = sb.dx  # (e, q)
    lam, mu = material.lame_lambda, material.lame_mu
    Gw = G * dx[None, None]
    A = np.einsum("aieq,bjeq->eaibj", Gw, G, optimize=True)  # ∫ ∂_i N_a ∂_j N_b
    lap = np.einsum("eaibi->eab", A)
    Ke = lam * A + mu * A.transpose(0, 1, 4, 3, 2)  # μ ∫ ∂_j N_a ∂_i N_b
    Ke = Ke + mu * np.einsum("eab,ij->eaibj", lap, np.eye(3))
    nel = Ke.shape[0]
    ndof = 3 * mesh.p.shape[1]
    K = _scatter(mesh.t, Ke.reshape(nel, 3 * nloc, 3 * nloc), ndof)
    M = None
    if with_mass:
        Nv = np.stack([np.array(sb.basis[a][0]) for a in range(nloc)], axis=0)  # (a, e, q)
        Me = material.density * np.einsum("aeq,beq,eq->eab", Nv, Nv, dx, optimize=True)
        Me = np.einsum("eab,ij->eaibj", Me, np.eye(3)).reshape(nel, 3 * nloc, 3 * nloc)
        M = _scatter(mesh.t, Me, ndof)
    return K, M


def assemble(
    mesh, material: Material | None = None, with_mass: bool = True, intorder: int | None = None
) -> SoleMatrices:
    """Assemble K (and M) of the linear-elastic sole (SI units)."""
    material = material or Material()
    if not isinstance(material, Material):
        raise ValueError(f"material must be a sole_fem.material.Material, got {type(material).__name__}")
    K, M = elasticity_matrices(mesh, material, with_mass, intorder)
    top, bottom = top_nodes(mesh), bottom_nodes(mesh)
    if len(top) < 3 or len(bottom) < 3:
        raise ValueError("the mesh must have nodes on its top face z = 0 and bottom face z = -H")
    return SoleMatrices(mesh, None, K, M, top, bottom)


def assemble_skfem(mesh, material: Material, with_mass: bool = True, intorder: int | None = None):
    """Reference assembly with scikit-fem's own forms on the vector basis (slower;
    used to check :func:`elasticity_matrices`). Returns (basis, K, M)."""
    basis = make_basis(mesh, intorder)
    nd = basis.nodal_dofs
    if not np.array_equal(nd, np.arange(3 * mesh.p.shape[1]).reshape(-1, 3).T):
        raise RuntimeError("unexpected DOF layout: expected x, y, z interleaved per node")
    lam, mu = lame_parameters(material.E, material.nu)
    K = linear_elasticity(lam, mu).assemble(basis).tocsr()
    M = _mass_form(material.density).assemble(basis).tocsr() if with_mass else None
    return basis, K, M


def rigid_map(points: np.ndarray, ref=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(3m, 6) map from plate motion q = [t, θ] to the displacements of m points
    (3, m) attached to it, interleaved x, y, z: u = t + θ × (p − ref)."""
    r = np.asarray(points, float).T - np.asarray(ref, float)
    m = r.shape[0]
    T = np.zeros((m, 3, 6))
    T[:, 0, 0] = T[:, 1, 1] = T[:, 2, 2] = 1.0
    # θ × r = [θy rz − θz ry, θz rx − θx rz, θx ry − θy rx]
    T[:, 0, 4], T[:, 0, 5] = r[:, 2], -r[:, 1]
    T[:, 1, 3], T[:, 1, 5] = -r[:, 2], r[:, 0]
    T[:, 2, 3], T[:, 2, 4] = r[:, 1], -r[:, 0]
    return T.reshape(3 * m, 6)


@dataclass
class PlateCondensation:
    """Result of :func:`condense_plate`.

    Attributes:
        K6: (6, 6) plate stiffness at ``ref`` (N/m, N/rad, N·m/m, N·m/rad).
        modes: (3n, 6) nodal displacements for a unit plate motion along each of the
            6 coordinates (bottom fixed); the static response to q is ``modes @ q``.
        ref: (3,) reference point, m.
    """

    K6: np.ndarray
    modes: np.ndarray
    ref: np.ndarray

    def displacement(self, q) -> np.ndarray:
        """(3n,) nodal displacements (m) for plate motion q = [t, θ] (m, rad)."""
        return self.modes @ np.asarray(q, float)

    def plate_motion(self, wrench) -> np.ndarray:
        """q = K6⁻¹ w: plate motion under the applied wrench w (N, N·m) at ``ref``."""
        return np.linalg.solve(self.K6, np.asarray(wrench, float))


def condense_plate(mats: SoleMatrices, ref=(0.0, 0.0, 0.0)) -> PlateCondensation:
    """Bottom bonded, top bonded to a rigid plate: K6 by a block Schur complement."""
    n = mats.n_nodes
    ndof = 3 * n
    top_d = (3 * mats.top[:, None] + np.arange(3)).ravel()
    bot_d = (3 * mats.bottom[:, None] + np.arange(3)).ravel()
    fixed = np.zeros(ndof, bool)
    fixed[top_d] = True
    fixed[bot_d] = True
    if np.intersect1d(top_d, bot_d).size:
        raise ValueError("top and bottom faces share nodes: the sole has zero thickness")
    inner = np.flatnonzero(~fixed)
    T = rigid_map(mats.mesh.p[:, mats.top], ref)
    K = mats.K
    U = np.zeros((ndof, 6))
    U[top_d] = T
    if inner.size:
        K_II = K[inner][:, inner].tocsc()
        rhs = -(K[inner][:, top_d] @ T)
        U[inner] = spla.splu(K_II).solve(rhs)
    K6 = U.T @ (K @ U)
    K6 = 0.5 * (K6 + K6.T)
    return PlateCondensation(K6=K6, modes=U, ref=np.asarray(ref, float))


def plate_stiffness(material: Material, mesh, ref=(0.0, 0.0, 0.0)) -> np.ndarray:
    """K6 (6×6, SI) of the sole mesh made of ``material``, at the point ``ref``
    (default: the top-face centre, the sole-frame origin)."""
    return condense_plate(assemble(mesh, material, with_mass=False), ref).K6
