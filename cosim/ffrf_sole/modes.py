"""The sole's reduced basis: Hurty–Craig–Bampton interface modes plus static
attachment modes of the bottom patches, Ritz-orthogonalised (see the package
docstring, :mod:`cosim.ffrf_sole`), and the foam's rigid-body mass properties."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from cosim.ffrf_sole.config import FFRFSoleConfig

if TYPE_CHECKING:
    import scipy.sparse as sp
    import skfem

    from sole_fem.linear import SoleMatrices


@dataclass
class SoleModes:
    """Reduced basis of one sole and its contact patches.

    Attributes:
        mesh: ``skfem.MeshHex`` (sole frame, m).
        K, M: full stiffness / mass (CSR, SI).
        Phi: (3n, m) mode basis (interleaved x, y, z per node), Ritz-orthogonal:
            Phiᵀ M Phi = I, Phiᵀ K Phi = diag(omega2).
        omega2: (m,) modal eigenvalues, rad²/s².
        top, bottom: node indices of the bonded top / ground-side bottom faces.
        bottom_area: (nb,) tributary area of each bottom node, m².
        patch_of_bottom: (nb,) patch index of each bottom node.
        patch_area: (np,) m²; patch_centre: (np, 3) area-weighted mean of the patch's
            bottom nodes, sole frame, m; patch_modes: (np, 3, m) rows of Phi averaged
            the same way (patch-point displacement = patch_modes @ eta); patch_size:
            (np, 2) the x, y extent of the union of the patch's nodes' tributary
            cells (a rectangle of area patch_area), m.
        n_eig, patches: how the basis was built; timings: dict of seconds.
    """

    mesh: skfem.MeshHex
    K: sp.csr_matrix
    M: sp.csr_matrix
    Phi: np.ndarray
    omega2: np.ndarray
    top: np.ndarray
    bottom: np.ndarray
    bottom_area: np.ndarray
    patch_of_bottom: np.ndarray
    patch_area: np.ndarray
    patch_centre: np.ndarray
    patch_modes: np.ndarray
    n_eig: int
    patches: tuple
    timings: dict = field(default_factory=dict)
    mats: SoleMatrices | None = None  # the sole_fem.linear.SoleMatrices the basis was built from
    patch_size: np.ndarray = None  # type: ignore[assignment]  # set by build_modes; (np, 2) x, y extent of each patch's tributary area, m

    @property
    def n_modes(self) -> int:
        return int(self.Phi.shape[1])

    @property
    def n_patches(self) -> int:
        return int(len(self.patch_area))

    @property
    def nodes(self) -> np.ndarray:
        """(n, 3) reference node positions in the sole frame, m."""
        return self.mesh.p.T

    def rigid_mass_properties(self) -> tuple:
        """(mass kg, centre of mass (3,) m, inertia tensor (3, 3) kg m² about the
        sole-frame origin) of the undeformed foam, from the consistent mass matrix
        (the same integrals Exudyn's ``ObjectFFRFreducedOrderInterface`` forms:
        ``totalMass``, ``chiU``, ``inertiaLocal``)."""
        Ms = self.M[0::3, 0::3]  # the scalar mass matrix (M = M_s ⊗ I₃, interleaved)
        X = self.nodes
        one = np.ones(len(X))
        mass = float(one @ (Ms @ one))
        com = (one @ (Ms @ X)) / mass
        C = X.T @ (Ms @ X)  # ∫ ρ r rᵀ dV
        J = np.trace(C) * np.eye(3) - C
        return mass, com, 0.5 * (J + J.T)

    def translation_participation(self) -> np.ndarray:
        """Ψ (3, m) = Nᵀ M Φ (N: the unit rigid translations): the modal force of a
        uniform body-frame acceleration field a is −Ψᵀ a, that of gravity Ψᵀ Rᵀ g."""
        nd = self.Phi.shape[0]
        N = np.zeros((nd, 3))
        for a in range(3):
            N[a::3, a] = 1.0
        return np.asarray((self.M @ N).T @ self.Phi)

    def eigenfrequencies_hz(self) -> np.ndarray:
        return np.sqrt(np.maximum(self.omega2, 0.0)) / (2 * np.pi)


def _tributary(v: np.ndarray) -> np.ndarray:
    d = np.diff(v)
    w = np.zeros(len(v))
    w[:-1] += d / 2
    w[1:] += d / 2
    return w


def _tributary_extent(v: np.ndarray) -> tuple:
    """(lower, upper) ends of the tributary interval of each of the sorted values v."""
    mid = 0.5 * (v[1:] + v[:-1])
    return np.r_[v[0], mid], np.r_[mid, v[-1]]


def patch_extents(X: np.ndarray, bottom: np.ndarray, pid: np.ndarray, npch: int) -> np.ndarray:
    """(np, 2) x, y size of each patch's region: the union of its bottom nodes'
    tributary cells on a structured box mesh (a rectangle)."""
    out = np.empty((npch, 2))
    for axis in (0, 1):
        vals = np.unique(X[bottom, axis])
        lo, hi = _tributary_extent(vals)
        k = np.searchsorted(vals, X[bottom, axis])
        a = np.full(npch, np.inf)
        b = np.full(npch, -np.inf)
        np.minimum.at(a, pid, lo[k])
        np.maximum.at(b, pid, hi[k])
        out[:, axis] = b - a
    return out


def bottom_tributary_areas(X: np.ndarray, bottom: np.ndarray) -> np.ndarray:
    """Tributary areas (m²) of the bottom nodes of a structured box mesh."""
    xs = np.unique(X[bottom, 0])
    ys = np.unique(X[bottom, 1])
    wx = _tributary(xs)[np.searchsorted(xs, X[bottom, 0])]
    wy = _tributary(ys)[np.searchsorted(ys, X[bottom, 1])]
    return wx * wy


def patch_index(xy: np.ndarray, length: float, width: float, px: int, py: int) -> np.ndarray:
    """Patch index (ix·py + iy) of points xy (k, 2) of the bottom face, m."""
    ix = np.clip(np.floor((xy[:, 0] + length / 2) / length * px + 1e-9).astype(int), 0, px - 1)
    iy = np.clip(np.floor((xy[:, 1] + width / 2) / width * py + 1e-9).astype(int), 0, py - 1)
    return ix * py + iy


def build_modes(cfg: FFRFSoleConfig | None = None, patches=None, n_eig=None, static_modes: bool = True) -> SoleModes:
    """Assemble the linear FEM of the sole (``sole_fem.linear``) and build the reduced
    basis described in the :mod:`cosim.ffrf_sole` docstring. ``patches`` / ``n_eig`` override ``cfg``;
    ``static_modes=False`` keeps the HCB interface modes only (for the study showing
    why the attachment modes are needed)."""
    import time

    import scipy.linalg as sla
    import scipy.sparse.linalg as spla
    from exudyn.FEM import HCBstaticModeSelection

    from sole_fem.export import to_fem_interface
    from sole_fem.linear import assemble
    from sole_fem.mesh import box_mesh

    cfg = cfg or FFRFSoleConfig()
    px, py = tuple(patches) if patches is not None else cfg.patches
    n_eig = cfg.n_eig if n_eig is None else int(n_eig)
    timings = {}
    t0 = time.perf_counter()
    mesh = box_mesh(cfg.length, cfg.width, cfg.thickness, *cfg.mesh)
    mats = assemble(mesh, cfg.material)
    assert mats.M is not None  # assemble builds the mass matrix unless asked not to
    K, M = mats.K.tocsr(), mats.M.tocsr()
    X = mesh.p.T
    n = X.shape[0]
    nd = 3 * n
    top, bot = mats.top, mats.bottom
    timings["assemble_s"] = time.perf_counter() - t0

    # HCB modes of the top interface (Exudyn's FEMinterface)
    t0 = time.perf_counter()
    E_modes = np.zeros((nd, 0))
    if n_eig > 0:
        fem = to_fem_interface(mats)
        fem.ComputeHurtyCraigBamptonModes([list(map(int, top))], n_eig, computationMode=HCBstaticModeSelection.RBE2)
        E_modes = np.asarray(fem.modeBasis["matrix"])
    timings["hcb_s"] = time.perf_counter() - t0

    # static modes: top clamped, bottom in-plane held
    t0 = time.perf_counter()
    topd = (3 * top[:, None] + np.arange(3)).ravel()
    bx, by, bz = 3 * bot, 3 * bot + 1, 3 * bot + 2
    fixed = np.concatenate([topd, bx, by])
    free = np.setdiff1d(np.arange(nd), fixed)
    lu = spla.splu(K[free][:, free].tocsc())
    xb = X[bot]
    G = np.zeros((nd, 3))
    G[bx, 0] = 1.0
    G[by, 1] = 1.0
    G[bx, 2] = -xb[:, 1]
    G[by, 2] = xb[:, 0]
    U = np.zeros((nd, 3))
    U[fixed] = G[fixed]
    U[free] = lu.solve(-(K[free][:, fixed] @ G[fixed]))
    area = bottom_tributary_areas(X, bot)
    pid = patch_index(xb[:, :2], cfg.length, cfg.width, px, py)
    npch = px * py
    if np.unique(pid).size != npch:
        raise ValueError(f"some of the {px} x {py} patches hold no bottom node of mesh {cfg.mesh}")
    F = np.zeros((nd, npch))
    F[bz, pid] = area
    V = np.zeros((nd, npch))
    V[free] = lu.solve(F[free])
    timings["static_modes_s"] = time.perf_counter() - t0

    # Ritz orthogonalisation
    t0 = time.perf_counter()
    if not static_modes and n_eig < 1:
        raise ValueError("static_modes=False needs n_eig ≥ 1 interface modes")
    Phi = np.hstack([U, V, E_modes]) if static_modes else E_modes
    Kr = Phi.T @ (K @ Phi)
    Mr = Phi.T @ (M @ Phi)
    Kr, Mr = 0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T)
    w2, Y = sla.eigh(Kr, Mr)
    Phi = Phi @ Y
    # a deterministic sign per mode (ARPACK's random start leaves the HCB modes' signs,
    # and so the Ritz vectors', to chance): each mode has a positive projection on a
    # fixed generic vector (not its largest entry: a symmetric sole has mirrored
    # entries of equal size)
    probe = np.random.default_rng(12345).standard_normal(Phi.shape[0])
    Phi *= np.where(probe @ Phi < 0.0, -1.0, 1.0)
    timings["ritz_s"] = time.perf_counter() - t0

    patch_area = np.bincount(pid, area, minlength=npch)
    Wm = np.zeros((npch, len(bot)))
    Wm[pid, np.arange(len(bot))] = area / patch_area[pid]
    centre = Wm @ xb
    Pb = Phi[(3 * bot[:, None] + np.arange(3)).ravel()].reshape(len(bot), 3, -1)
    patch_modes = np.einsum("pb,bdm->pdm", Wm, Pb)
    return SoleModes(
        mesh=mesh,
        K=K,
        M=M,
        Phi=Phi,
        omega2=w2,
        top=top,
        bottom=bot,
        bottom_area=area,
        patch_of_bottom=pid,
        patch_area=patch_area,
        patch_centre=centre,
        patch_modes=patch_modes,
        n_eig=n_eig,
        patches=(px, py),
        timings=timings,
        mats=mats,
        patch_size=patch_extents(X, bot, pid, npch),
    )


def _rigid_rows(points: np.ndarray) -> np.ndarray:
    """(k, 3, 6): displacement of points (k, 3) for small frame motion [t, θ]."""
    k = len(points)
    T = np.zeros((k, 3, 6))
    T[:, 0, 0] = T[:, 1, 1] = T[:, 2, 2] = 1.0
    r = points
    T[:, 0, 4], T[:, 0, 5] = r[:, 2], -r[:, 1]
    T[:, 1, 3], T[:, 1, 5] = -r[:, 2], r[:, 0]
    T[:, 2, 3], T[:, 2, 4] = r[:, 1], -r[:, 0]
    return T


def reduced_plate_stiffness(modes: SoleModes, cfg: FFRFSoleConfig | None = None) -> np.ndarray:
    """K6 (6×6, SI, at the top-face centre) of the *reduced* sole with every patch
    stuck to flat ground by the contact penalty of ``cfg`` (normal and tangential):
    the linear static stiffness the Exudyn body has when standing (no lift-off).
    Compare with :func:`sole_fem.linear.condense_plate` (bottom bonded)."""
    cfg = cfg or FFRFSoleConfig()
    EH = cfg.E / cfg.thickness
    kn = cfg.penalty * EH * modes.patch_area
    kt = cfg.tangential_penalty * EH * modes.patch_area
    T = _rigid_rows(modes.patch_centre)  # (np, 3, 6)
    P = modes.patch_modes  # (np, 3, m)
    kd = np.stack([kt, kt, kn], axis=1)  # flat ground: normal = z
    S = np.diag(modes.omega2) + np.einsum("pdm,pd,pdk->mk", P, kd, P)
    C = np.einsum("pdm,pd,pdk->mk", P, kd, T)
    Kpp = np.einsum("pdj,pd,pdk->jk", T, kd, T)
    K6 = Kpp - C.T @ np.linalg.solve(S, C)
    return 0.5 * (K6 + K6.T)
