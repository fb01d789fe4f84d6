"""The flexible-multibody sole (``--sole ffrf``): the FEM foam as an Exudyn
``ObjectFFRFreducedOrder`` body, in contact with a terrain height field.

Frames and units (SI, radians). The sole's FFRF reference frame is the foot's sole
frame: origin at the centre of the foam's top face (where it is bonded to the rigid
foot), x forward, y left, z up; the foam occupies z ∈ [−H, 0] in that frame (the mesh
of :func:`sole_fem.mesh.box_mesh`). The FFRF rigid node therefore *is* the sole frame,
and the foot is joined to it rigidly (a ``GenericJoint`` on ``MarkerNodeRigid`` of the
body's rigid node: measured ~5× cheaper than averaging the top nodes).

Mode basis (all with the top face clamped to the frame, so the frame carries the rigid
motion and the top stays bonded to the foot):

1. Hurty–Craig–Bampton modes for the top interface: Exudyn's
   ``FEMinterface.ComputeHurtyCraigBamptonModes([top], n_eig, RBE2)``; with one
   interface and ``excludeRigidBodyMotion`` these are the fixed-top normal modes
   (bottom free; ~300 Hz for the default sole).
2. Static attachment modes for the bottom: the top clamped, the bottom's in-plane
   motion held to an in-plane rigid motion (what a sticking ground imposes, see below),
   and (a) the 3 in-plane constraint modes (unit bottom translation x, y and spin about
   z) and (b) one unit normal load per bottom *patch* (``px × py`` patches, the load
   spread over the patch's bottom nodes by their tributary areas).

   Why the bottom is held in-plane: interface modes alone are ~10× too stiff in
   compression (measured); plain unit-load attachment modes with a free bottom, in
   contact with a penalty at every bottom node, still lock (K_zz 1.27× and the tilt
   stiffness ~2× too high with 231 modes): the penalty enforces nodal stick that the
   basis cannot represent. With stick, the bottom's in-plane displacement in the
   frame is exactly an in-plane rigid motion (small rotations), so holding it makes
   the 3 constraint modes exact, and the normal problem becomes one load per patch.

The basis is Ritz-orthogonalised (reduced M = I, K diagonal) and given to Exudyn by
setting ``fem.modeBasis``.

Contact (``PatchContact``): one contact point per bottom patch, the patch's
area-weighted mean bottom point (exactly linear in the modal coordinates, and dual to
the patch's attachment load, so a stiff penalty does not lock). Normal: unilateral
penalty + damping along the terrain normal, pressure-scaled (stiffness per patch
``k_n = c_n · E/H · A_patch``). Tangential: an elastic–plastic "stick anchor" (bristle)
law — each patch in contact is tied to an anchor point on the ground by a tangential
spring-damper; the force is capped at μ F_n (Coulomb); after each step the anchor is
moved so that the spring force does not exceed μ F_n (slip) and follows the patch when
it is off the ground. This holds a standing foot with zero creep (a regularized
velocity-based Coulomb law creeps at v ≈ v_ε · F_t / (μ F_n)), it is not GeneralContact
friction (which hung the solver on position-only markers when tried), and it needs no
per-contact Python object. The force is a vectorised numpy function in the
``forceUserFunction`` of an ``ObjectGenericODE2`` on the sole's two nodes, with an
analytic Jacobian (Bᵀ K B, the contact stiffness mapped through the patch-point
Jacobian B) in its ``jacobianUserFunction``.

How the contact enters the time step (``FFRFSoleConfig.scheme``):

- ``"linearized"`` (default). Once per step, in :meth:`FFRFSole.pre_step` (call it
  from the simulation's PreStep user function), the anchors are updated and the
  patch law is linearized at the step start (:meth:`PatchContact.linearize`): a
  patch is in contact if it pushes now or its normal force predicted for the step's
  end is positive; it sticks (tangential spring-damper to its anchor) unless its
  trial force exceeds μ F_n, then it slides with μ F_n(q) along the frozen trial
  direction; the terrain is the tangent plane at the patch. The sole's force is then
  ``Q0 − K (q − q0) − D (q̇ − q̇0)``, handed to Exudyn as the stiffness, damping and
  force vector of a plain ``ObjectGenericODE2`` (no Python in the Newton loop).
  Switching happens between steps only, as in ``cosim.soles`` for the point soles.
- ``"newton"``: the nonlinear law in a ``forceUserFunction`` with an analytic
  ``jacobianUserFunction``, evaluated at every Newton iteration. It stands, but
  Newton stalls when a walking foot unloads (patches switching between stick, slip
  and lift-off inside the iteration: ``paper_flat`` stopped at t = 2.26 s) and ~15 ms
  after landing on gravel. Kept for comparison.

Status (measured; ``tests/test_ffrf_sole.py``, ``tests/test_ffrf_walk.py``,
``benchmarks/bench_ffrf.py``): on flat ground the rig (one sole under a 19.5 kg
block) carries the load to 0.01 %, compresses 0.316 mm (neo-Hookean contact FEM:
0.308 mm), pitches within 6 % of the FEM under a 2 cm CoP offset and holds a
10 %-of-weight shear with no creep. With the robot (``cosim.simulation``,
``sole="ffrf"``) ``paper_flat`` and ``paper_gravel`` walk in closed loop; per-foot F_z
differs from the ``bed`` sole by 13.8 N rms on flat ground and 9.7 N rms on gravel
(``softsole compare-soles``). Cost: the real-time factor is ~0.04–0.05 walking,
~0.12 standing. Most of it is Exudyn recomputing the Newton Jacobian (numerical
differentiation of the FFRF body: 34 ms per sole at 93 modes, growing as
n_modes^2.8): every change of the contact set alters the stiffness in the sole's
soft modal directions, and the modified Newton then needs a fresh Jacobian (about
11 updates per 100 steps in single support).
"""
from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

sys.exudynFast = True  # noqa: E402  (measured: 1.6-1.8x faster)

__all__ = [
    "FFRFSoleConfig",
    "SoleModes",
    "build_modes",
    "reduced_plate_stiffness",
    "mode_convergence",
    "PatchContact",
    "FFRFSole",
    "SoleRig",
    "RigResult",
]

GRAVITY = 9.81
#: Penetration over which the normal contact damping is faded in, m.
DAMPING_RAMP = 2e-6
#: How the contact force enters the time step (see FFRFSoleConfig.scheme).
CONTACT_SCHEMES = ("linearized", "newton")


@dataclass
class FFRFSoleConfig:
    """Parameters of the FFRF sole (SI units).

    Attributes:
        length, width, thickness: foam block, m (defaults: the paper's HRP-4 sole).
        mesh: (nx, ny, nz) hex divisions of :func:`sole_fem.mesh.box_mesh`.
        patches: (px, py) bottom patches = contact points; pitch L/px, W/py must be
            ≤ ``max_pitch`` (default 0.02 m, no coarser than the stones).
        n_eig: number of fixed-top (HCB interface) normal modes.
        E, nu, density: foam (Pa, -, kg/m³); defaults from ``sole_fem.material``.
        penalty: normal contact stiffness factor c_n: k_n = c_n E/H per unit area.
        tangential_penalty: same for the tangential stick spring.
        contact_damping: normal contact damping per unit area and per unit
            penalty-stiffness, s (d_n = contact_damping · k_n).
        friction: Coulomb coefficient μ.
        stiffness_damping: stiffness-proportional (Rayleigh) damping of the modal
            coordinates, s.
        max_pitch: largest allowed patch pitch, m.
        scheme: how the contact enters the time step: "linearized" (default: the
            patch forces linearized once per step at its start, active set predicted
            for the step's end, stick/slip frozen; the Newton solve sees a linear
            force) or "newton" (the nonlinear law evaluated in every Newton iteration
            through user functions; does not converge when a walking foot unloads).
    """

    length: float = 0.224
    width: float = 0.13
    thickness: float = 0.02
    mesh: tuple = (23, 13, 4)
    patches: tuple = (12, 7)
    n_eig: int = 6
    E: float = 0.32e6
    nu: float = 0.31
    density: float = 200.0
    penalty: float = 100.0
    tangential_penalty: float = 100.0
    contact_damping: float = 2e-3
    friction: float = 0.8
    stiffness_damping: float = 2e-3
    max_pitch: float = 0.02
    scheme: str = "linearized"

    def __post_init__(self):
        if self.scheme not in CONTACT_SCHEMES:
            raise ValueError(f"FFRF contact scheme must be one of {', '.join(CONTACT_SCHEMES)}, "
                             f"got {self.scheme!r}")
        for name in ("length", "width", "thickness", "E", "density", "penalty",
                     "tangential_penalty", "max_pitch"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"FFRF sole {name} must be a positive finite number, got {v!r}")
        for name in ("contact_damping", "friction", "stiffness_damping"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"FFRF sole {name} must be a finite number ≥ 0, got {v!r}")
        if not (-1.0 < self.nu < 0.5):
            raise ValueError(f"Poisson's ratio nu must be in (-1, 0.5), got {self.nu!r}")
        for name, n in (("mesh", 3), ("patches", 2)):
            v = tuple(getattr(self, name))
            if len(v) != n or not all(isinstance(k, (int, np.integer)) and not isinstance(k, bool)
                                      and k >= 1 for k in v):
                raise ValueError(f"FFRF sole {name} must be {n} integers ≥ 1, got {v!r}")
            setattr(self, name, tuple(int(k) for k in v))
        if isinstance(self.n_eig, bool) or not isinstance(self.n_eig, (int, np.integer)) or self.n_eig < 0:
            raise ValueError(f"n_eig must be an integer ≥ 0, got {self.n_eig!r}")
        px, py = self.patches
        nx, ny, _ = self.mesh
        if px > nx + 1 or py > ny + 1:
            raise ValueError(f"patches {self.patches} finer than the bottom nodes of mesh {self.mesh}")
        pitch = (self.length / px, self.width / py)
        if max(pitch) > self.max_pitch * (1 + 1e-9):
            raise ValueError(
                f"patch pitch {pitch[0] * 1e3:.1f} x {pitch[1] * 1e3:.1f} mm is coarser than "
                f"max_pitch = {self.max_pitch * 1e3:.1f} mm: use more patches")

    @property
    def material(self):
        from sole_fem.material import Material

        return Material(E=float(self.E), nu=float(self.nu), density=float(self.density))


# --------------------------------------------------------------------- modes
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
            the same way (patch-point displacement = patch_modes @ eta).
        n_eig, patches: how the basis was built; timings: dict of seconds.
    """

    mesh: object
    K: object
    M: object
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
    mats: object = None  # the sole_fem.linear.SoleMatrices the basis was built from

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

    def eigenfrequencies_hz(self) -> np.ndarray:
        return np.sqrt(np.maximum(self.omega2, 0.0)) / (2 * np.pi)


def _tributary(v: np.ndarray) -> np.ndarray:
    d = np.diff(v)
    w = np.zeros(len(v))
    w[:-1] += d / 2
    w[1:] += d / 2
    return w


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


def build_modes(cfg: FFRFSoleConfig | None = None, patches=None, n_eig=None,
                static_modes: bool = True) -> SoleModes:
    """Assemble the linear FEM of the sole (``sole_fem.linear``) and build the reduced
    basis described in the module docstring. ``patches`` / ``n_eig`` override ``cfg``;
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
        fem.ComputeHurtyCraigBamptonModes([list(map(int, top))], n_eig,
                                          computationMode=HCBstaticModeSelection.RBE2)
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
    return SoleModes(mesh=mesh, K=K, M=M, Phi=Phi, omega2=w2, top=top, bottom=bot,
                     bottom_area=area, patch_of_bottom=pid, patch_area=patch_area,
                     patch_centre=centre, patch_modes=patch_modes, n_eig=n_eig,
                     patches=(px, py), timings=timings, mats=mats)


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


def mode_convergence(cfg: FFRFSoleConfig | None = None, grids=((2, 2), (4, 3), (6, 4), (8, 5), (12, 7)),
                     n_eigs=(0, 6), load: float | None = None) -> list[dict]:
    """Convergence of the reduced sole's static compression and tilt under the standing
    load with the number of modes, against the full linear FEM with a bonded bottom.

    For each patch grid and number of HCB modes: the compression δ_z = F_z/K_zz under
    ``load`` (default F_z0 = 39 kg · g / 2) and the roll / pitch tilt under a moment
    that moves the CoP by 2 cm (M = 0.02 m · F_z), and their ratio to the full FEM.
    Grids coarser than ``cfg.max_pitch`` are allowed here (study only).
    """
    from sole_fem.linear import assemble, condense_plate
    from sole_fem.mesh import box_mesh

    cfg = cfg or FFRFSoleConfig()
    load = 39.0 * GRAVITY / 2 if load is None else float(load)
    mesh = box_mesh(cfg.length, cfg.width, cfg.thickness, *cfg.mesh)
    K6 = condense_plate(assemble(mesh, cfg.material, with_mass=False)).K6
    # the foot pushes down with F_z at the CoP (0.02, 0.02) m: moment (−y F, x F, 0)
    wrench = np.array([0.0, 0.0, -load, -0.02 * load, 0.02 * load, 0.0])
    full = np.linalg.solve(K6, wrench)
    rows = []
    for grid in grids:
        for ne in n_eigs:
            m = build_modes(cfg, patches=grid, n_eig=ne)
            K6r = reduced_plate_stiffness(m, cfg)
            red = np.linalg.solve(K6r, wrench)
            rows.append({
                "patches": tuple(grid), "n_eig": int(ne), "n_modes": m.n_modes,
                "compression_m": float(-red[2]), "tilt_x_rad": float(red[3]), "tilt_y_rad": float(red[4]),
                "compression_ratio": float(red[2] / full[2]),
                "tilt_x_ratio": float(red[3] / full[3]), "tilt_y_ratio": float(red[4] / full[4]),
                "full_compression_m": float(-full[2]),
            })
    return rows


# ------------------------------------------------------------------- contact
def _cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a × b for (k, 3) arrays (b may be (3,)); faster than np.cross."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _skew_rows(r: np.ndarray) -> np.ndarray:
    """(k, 3, 3) skew matrices [r]× of rows r (k, 3)."""
    S = np.zeros((len(r), 3, 3))
    S[:, 0, 1], S[:, 0, 2] = -r[:, 2], r[:, 1]
    S[:, 1, 0], S[:, 1, 2] = r[:, 2], -r[:, 0]
    S[:, 2, 0], S[:, 2, 1] = -r[:, 1], r[:, 0]
    return S


def ep_rotation(ep: np.ndarray) -> np.ndarray:
    """Rotation matrix of Euler parameters (e0, e1, e2, e3) (not renormalised)."""
    e0, e1, e2, e3 = ep
    return np.array([
        [1 - 2 * (e2 * e2 + e3 * e3), 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)],
        [2 * (e1 * e2 + e0 * e3), 1 - 2 * (e1 * e1 + e3 * e3), 2 * (e2 * e3 - e0 * e1)],
        [2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), 1 - 2 * (e1 * e1 + e2 * e2)],
    ])


def ep_glocal(ep: np.ndarray) -> np.ndarray:
    """G_local (3×4): body-frame angular velocity ω_local = G_local · ė."""
    e0, e1, e2, e3 = ep
    return 2.0 * np.array([[-e1, e0, e3, -e2], [-e2, -e3, e0, e1], [-e3, e2, -e1, e0]])


@dataclass
class ContactState:
    """Contact of the patches at one instant (world axes, SI).

    Attributes: x (np, 3) patch points, m; v (np, 3) their velocities, m/s;
    normal (np, 3) terrain normals; penetration (np,) m (> 0 in contact);
    force (np, 3) ground force on each patch, N; fn (np,) normal force, N;
    active (np,) bool; slipping (np,) bool.
    """

    x: np.ndarray
    v: np.ndarray
    normal: np.ndarray
    penetration: np.ndarray
    force: np.ndarray
    fn: np.ndarray
    active: np.ndarray
    slipping: np.ndarray


class PatchContact:
    """Vectorised unilateral penalty + stick-anchor Coulomb contact of the sole's
    bottom patches with a terrain height field (see the module docstring).

    Generalized coordinates of the sole (what Exudyn passes to the user functions):
    q = [p (3), e (4 Euler parameters), η (m modal)], the rigid node's position p
    (world, m) and orientation R(e) of the sole frame, and the modal coordinates.
    A patch point is x = p + R (c + Φ̄ η).
    """

    def __init__(self, modes: SoleModes, cfg: FFRFSoleConfig, ground, ground_shift: float = 0.0):
        from sole_fem.ground import Ground

        self.height_field = hasattr(ground, "height_normal")  # a cosim.terrain.HeightField
        if not (isinstance(ground, Ground) or self.height_field):
            raise ValueError("ground must be a sole_fem.ground.Ground or a cosim.terrain.HeightField, "
                             f"got {type(ground).__name__}")
        self.modes = modes
        self.cfg = cfg
        self.ground = ground
        self.shift = float(ground_shift)
        self.flat = type(ground).__name__ == "FlatGround" or bool(getattr(ground, "flat", False))
        self.z_flat = float(getattr(ground, "z", getattr(ground, "z0", 0.0))) if self.flat else 0.0
        EH = cfg.E / cfg.thickness
        A = modes.patch_area
        self.kn = cfg.penalty * EH * A
        self.kt = cfg.tangential_penalty * EH * A
        self.dn = cfg.contact_damping * self.kn
        self.dt = cfg.contact_damping * self.kt
        self.mu = float(cfg.friction)
        self.C = modes.patch_centre
        self.P = modes.patch_modes
        self.P2 = np.ascontiguousarray(modes.patch_modes.reshape(-1, modes.n_modes))  # (3 np, m)
        self.m = modes.n_modes
        self.anchor = None  # (np, 3) world
        self.frozen = None  # the linearized step's patch law (see linearize)
        self.n_force_calls = 0
        self.n_jac_calls = 0
        self.t_force = 0.0  # wall time spent in generalized_force / jacobian, s
        self.t_jac = 0.0

    # terrain
    def height_normal(self, x):
        if self.flat:
            h = np.full(len(x), self.z_flat + self.shift)
            n = np.zeros((len(x), 3))
            n[:, 2] = 1.0
            return h, n
        if self.height_field:
            h, n = self.ground.height_normal(x[:, 0], x[:, 1])
            return np.asarray(h) + self.shift, np.asarray(n).T
        h = self.ground.height(x[:, 0], x[:, 1]) + self.shift
        hx, hy = self.ground.gradient(x[:, 0], x[:, 1])
        n = np.column_stack([-hx, -hy, np.ones_like(hx)])
        n /= np.linalg.norm(n, axis=1)[:, None]
        return h, n

    def kinematics(self, q, q_t):
        q = np.asarray(q, float)
        q_t = np.asarray(q_t, float)
        p, e, eta = q[:3], q[3:7], q[7:]
        R = ep_rotation(e)
        G = ep_glocal(e)
        r = self.C + (self.P2 @ eta).reshape(-1, 3)  # (np, 3) local
        x = p + r @ R.T
        w = G @ q_t[3:7]
        v = q_t[:3] + (-_cross_rows(r, w) + (self.P2 @ q_t[7:]).reshape(-1, 3)) @ R.T
        return R, G, r, x, v

    def evaluate(self, q, q_t) -> tuple:
        """(ContactState, R, G, r): contact forces for the sole coordinates q, q_t."""
        R, G, r, x, v = self.kinematics(q, q_t)
        if self.anchor is None:
            self.anchor = x.copy()
        h, n = self.height_normal(x)
        pen = (h - x[:, 2]) * n[:, 2]
        active = pen > 0.0
        vn = (v * n).sum(axis=1)
        # damping faded in over the first DAMPING_RAMP of penetration: no force jump
        # at touch-down (a jump there stalls Newton when patches land on stones)
        ramp = np.clip(pen / DAMPING_RAMP, 0.0, 1.0)
        fn = np.where(active, self.kn * pen - ramp * self.dn * vn, 0.0)
        fn = np.maximum(fn, 0.0)
        s = x - self.anchor
        s_t = s - (s * n).sum(axis=1)[:, None] * n
        v_t = v - vn[:, None] * n
        ft = -(self.kt[:, None] * s_t + self.dt[:, None] * v_t)
        ft[~active] = 0.0
        mag = np.linalg.norm(ft, axis=1)
        lim = self.mu * fn
        slip = mag > lim
        scale = np.where(slip, lim / np.maximum(mag, 1e-300), 1.0)
        ft *= scale[:, None]
        f = fn[:, None] * n + ft
        return ContactState(x, v, n, pen, f, fn, active, slip & active), R, G, r

    def generalized_force(self, q, q_t) -> np.ndarray:
        """Q (7 + m): generalized contact force on [p, e, η]."""
        t0 = time.perf_counter()
        self.n_force_calls += 1
        st, R, G, r = self.evaluate(q, q_t)
        f_loc = st.force @ R  # rows R^T f
        Q = np.empty(7 + self.m)
        Q[:3] = st.force.sum(axis=0)
        Q[3:7] = G.T @ _cross_rows(r, f_loc).sum(axis=0)
        Q[7:] = f_loc.reshape(-1) @ self.P2
        self.t_force += time.perf_counter() - t0
        return Q

    def jacobian(self, q, q_t, f_q: float, f_qt: float) -> np.ndarray:
        """f_q · (−∂Q/∂q) + f_qt · (−∂Q/∂q̇), approximated by Bᵀ K B and Bᵀ D B with
        the normal stiffness of the patches in contact, plus the tangential stick
        stiffness of those that stick (geometric terms dropped)."""
        t0 = time.perf_counter()
        self.n_jac_calls += 1
        nq = 7 + self.m
        st, R, G, r = self.evaluate(q, q_t)
        x, n_all, act = st.x, st.normal, st.active
        h = x[:, 2] + st.penetration / n_all[:, 2]
        n = n_all
        # slipping patches: no tangential stiffness (the Coulomb cap does not grow
        # with the tangential displacement); a stick stiffness there stalls Newton
        stick = (~st.slipping[act]).astype(float)
        if not np.any(act):
            self.t_jac += time.perf_counter() - t0
            return np.zeros((nq, nq))
        r, n = r[act], n[act]
        B = self.patch_jacobian(R, G, r, self.P[act])
        nn = np.einsum("pi,pj->pij", n, n)
        tt = np.eye(3)[None] - nn
        Kp = self.kn[act, None, None] * nn + (stick * self.kt[act])[:, None, None] * tt
        ramp = np.clip(((h - x[:, 2]) * n_all[:, 2])[act] / DAMPING_RAMP, 0.0, 1.0)
        Dp = (ramp * self.dn[act])[:, None, None] * nn + (stick * self.dt[act])[:, None, None] * tt
        W = f_q * Kp + f_qt * Dp
        WB = np.matmul(W, B)  # (k, 3, nq)
        J = B.reshape(-1, nq).T @ WB.reshape(-1, nq)
        self.t_jac += time.perf_counter() - t0
        return J

    def update_anchors(self, q, q_t) -> ContactState:
        """Once per step: move the anchors of slipping patches to the Coulomb cone and
        let patches off the ground carry their anchor along."""
        st, R, G, r = self.evaluate(q, q_t)
        x, n = st.x, st.normal
        s = x - self.anchor
        s_t = s - np.einsum("pd,pd->p", s, n)[:, None] * n
        spring = self.kt * np.linalg.norm(s_t, axis=1)
        lim = self.mu * st.fn
        a = self.anchor
        off = ~st.active
        a[off] = x[off]
        sl = st.active & (spring > lim)
        if np.any(sl):
            frac = (lim[sl] / np.maximum(spring[sl], 1e-300))[:, None]
            a[sl] = x[sl] - frac * s_t[sl]
        return st

    def patch_jacobian(self, R, G, r, P) -> np.ndarray:
        """B (k, 3, 7 + m): ∂x/∂[p, e, η] of the patch points with local positions r
        (k, 3) and patch modes P (k, 3, m)."""
        B = np.zeros((len(r), 3, 7 + self.m))
        B[:, :, :3] = np.eye(3)
        B[:, :, 3:7] = -np.matmul(np.matmul(R, _skew_rows(r)), G)
        B[:, :, 7:] = np.matmul(R, P)
        return B

    def linearize(self, q, q_t, h: float) -> tuple:
        """The contact of one time step of length ``h`` (s) starting at (q, q_t), as a
        force linear in the sole's coordinates: ``Q(q', q̇') ≈ Q0 − K (q' − q) −
        D (q̇' − q̇)``. Returns (Q0, K, D); call after :meth:`update_anchors`.

        Within the step the law is frozen: a patch is in contact if it pushes now or
        its normal force *predicted for the step's end* (penetration advanced by its
        normal velocity) is positive, so that a landing patch pushes during the step
        in which it lands; a patch sticks (tangential spring-damper to its
        anchor) unless its trial force exceeds μ F_n at the step start, in which case
        it slides with the force μ F_n(q') along the frozen trial direction; the
        terrain is its tangent plane at the patch. Newton then sees a smooth, in the
        contact exactly linear, force: switching happens only between steps, which
        is what makes a foot that unloads converge (the nonlinear law, switching
        inside Newton, stalls there). Geometric stiffness terms are dropped (O(F r)
        ≈ 40 N m/rad against a contact rotational stiffness of ~1e3 N m/rad).
        """
        R, G, r, x, v = self.kinematics(q, q_t)
        if self.anchor is None:
            self.anchor = x.copy()
        hgt, n = self.height_normal(x)
        pen = (hgt - x[:, 2]) * n[:, 2]
        vn = (v * n).sum(axis=1)
        # full normal damping from touch-down: a force jump between steps does not
        # trouble the Newton solve within one (the ramp of the "newton" scheme is
        # not needed, and a patch landing undamped would bounce off the stiff penalty)
        fn0 = self.kn * pen - self.dn * vn
        # in contact: pushing now, or landing within the step (normal force predicted
        # for the step's end positive)
        pen_end = pen - vn * h
        act = ((pen > 0.0) & (fn0 > 0.0)) | ((pen_end > 0.0) & (self.kn * pen_end - self.dn * vn > 0.0))
        s = x - self.anchor
        s_t = s - (s * n).sum(axis=1)[:, None] * n
        v_t = v - vn[:, None] * n
        trial = -(self.kt[:, None] * s_t + self.dt[:, None] * v_t)
        mag = np.linalg.norm(trial, axis=1)
        slip = act & (mag > self.mu * np.maximum(fn0, 0.0))
        d = trial / np.maximum(mag, 1e-300)[:, None]
        ft0 = np.where(slip[:, None], self.mu * fn0[:, None] * d, trial)
        f0 = np.where(act[:, None], fn0[:, None] * n + ft0, 0.0)
        nn = np.einsum("pi,pj->pij", n, n)
        tt = np.eye(3)[None] - nn
        dn_ = np.einsum("pi,pj->pij", d, n)
        # tangential tangent: the stick spring-damper for every patch in contact, also
        # for those sliding (an elastic predictor: the cap is applied again at the
        # next step's anchor update). The slide's exact tangent (0 along the
        # tangent plane) would change the system matrix whenever a patch toggles
        # between stick and slip, and every such change costs Exudyn a Jacobian.
        a = act.astype(float)[:, None, None]
        sl = slip.astype(float)[:, None, None]
        kn = self.kn[:, None, None]
        Kp = a * (kn * nn + self.kt[:, None, None] * tt) + sl * self.mu * kn * dn_
        # the normal and tangential dampers are the same multiple c of their springs
        # (__init__), so the damping tangent is c times the stiffness tangent
        c = self.cfg.contact_damping
        Dp = c * Kp
        f_loc = f0 @ R
        nq = 7 + self.m
        Q0 = np.empty(nq)
        Q0[:3] = f0.sum(axis=0)
        Q0[3:7] = G.T @ _cross_rows(r, f_loc).sum(axis=0)
        Q0[7:] = f_loc.reshape(-1) @ self.P2
        K = np.zeros((nq, nq))
        D = np.zeros((nq, nq))
        if np.any(act):
            B = self.patch_jacobian(R, G, r[act], self.P[act])
            Bf = B.reshape(-1, nq)
            K = Bf.T @ np.matmul(Kp[act], B).reshape(-1, nq)
            D = c * K
        self.frozen = {"x": x, "v": v, "f": f0, "K": Kp, "D": Dp, "active": act,
                       "slipping": slip,
                       # what evaluate_frozen gives at the step start, without recomputing
                       "start": ContactState(x, v, n, pen, f0, (f0 * n).sum(axis=1), act.copy(),
                                             slip.copy())}
        return Q0, K, D

    def evaluate_frozen(self, q, q_t) -> ContactState:
        """The patch forces the linearized step applies at (q, q_t) (see
        :meth:`linearize`; what the sole actually receives in that scheme)."""
        fr = self.frozen
        if fr is None:
            raise ValueError("no linearized contact yet: call linearize() first")
        R, G, r, x, v = self.kinematics(q, q_t)
        hgt, n = self.height_normal(x)
        pen = (hgt - x[:, 2]) * n[:, 2]
        dx, dv = x - fr["x"], v - fr["v"]
        f = fr["f"] - np.einsum("pij,pj->pi", fr["K"], dx) - np.einsum("pij,pj->pi", fr["D"], dv)
        f[~fr["active"]] = 0.0
        fn = (f * n).sum(axis=1)
        return ContactState(x, v, n, pen, f, fn, fr["active"].copy(), fr["slipping"].copy())


# --------------------------------------------------------------- Exudyn body
class FFRFSole:
    """One sole as an Exudyn ``ObjectFFRFreducedOrder`` plus its terrain contact.

    Usage: ``sole = FFRFSole(cfg, ground=...)``; ``sole.add_to(mbs, position, rotation)``
    (before ``mbs.Assemble()``), join ``sole.marker`` (a ``MarkerNodeRigid`` on the
    sole frame) to the foot, and call ``sole.pre_step(mbs)`` once per step.
    """

    def __init__(self, cfg: FFRFSoleConfig | None = None, modes: SoleModes | None = None,
                 ground=None, name: str = "sole"):
        from sole_fem.ground import FlatGround

        self.cfg = cfg or FFRFSoleConfig()
        self.modes = modes if modes is not None else build_modes(self.cfg)
        self.ground = ground if ground is not None else FlatGround()
        self.name = str(name)
        self.contact = None
        self.mbs = None
        self.t_pre_step = 0.0  # wall time in pre_step, s
        self.step_size = 1e-3  # s, the step the linearized contact predicts over

    def add_to(self, mbs, position, rotation=None, gravity=(0.0, 0.0, -GRAVITY), ground_shift: float = 0.0):
        """Add the sole with its frame (top-face centre) at ``position`` (world, m) and
        orientation ``rotation`` (3×3, default identity). ``ground_shift`` (m) is added
        to the terrain height. Returns the rigid-node marker (``MarkerNodeRigid``)."""
        import exudyn as exu
        import exudyn.itemInterface as eii
        from exudyn.FEM import ObjectFFRFreducedOrderInterface

        from sole_fem.export import to_fem_interface

        position = np.asarray(position, float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise ValueError(f"sole position must be 3 finite numbers (m), got {position!r}")
        R0 = np.eye(3) if rotation is None else np.asarray(rotation, float)
        if R0.shape != (3, 3) or not np.allclose(R0 @ R0.T, np.eye(3), atol=1e-8):
            raise ValueError("sole rotation must be a 3x3 rotation matrix")
        m = self.modes
        if m.mats is None:
            raise ValueError("the mode basis lacks its assembled FEM (SoleModes.mats): build it "
                             "with build_modes")
        fem = to_fem_interface(m.mats)  # nodes, hexahedra, surface, M, K, node sets
        fem.modeBasis = {"matrix": m.Phi, "type": "HCBmodes"}
        fem.eigenValues = m.omega2
        cms = ObjectFFRFreducedOrderInterface(fem)
        cms.AddObjectFFRFreducedOrder(
            mbs, positionRef=list(position), rotationMatrixRef=R0.tolist(),
            stiffnessProportionalDamping=self.cfg.stiffness_damping,
            gravity=list(gravity), color=[0.2, 0.4, 0.9, 1.0], name=self.name)
        self.cms = cms
        self.node_rigid = cms.nRigidBody
        self.node_modal = cms.nGenericODE2
        self.object = cms.oFFRFreducedOrder
        ref = np.asarray(mbs.GetNodeParameter(self.node_rigid, "referenceCoordinates"), float)
        self.q_ref = np.concatenate([ref, np.zeros(m.n_modes)])
        self.contact = PatchContact(m, self.cfg, self.ground, ground_shift)
        contact = self.contact
        q_ref = self.q_ref

        nq = 7 + m.n_modes
        if self.cfg.scheme == "linearized":
            # K, D and the force vector are set once per step in pre_step
            Z = np.zeros((nq, nq))
            self.contact_object = mbs.AddObject(eii.ObjectGenericODE2(
                name=f"{self.name}_contact", nodeNumbers=[self.node_rigid, self.node_modal],
                massMatrix=Z, stiffnessMatrix=Z, dampingMatrix=Z, forceVector=[0.0] * nq,
                visualization=eii.VObjectGenericODE2(show=False)))
        else:
            def uf_force(mbs_, t, item, q, q_t):
                return contact.generalized_force(q_ref + np.asarray(q), q_t)

            def uf_jac(mbs_, t, item, q, q_t, f_q, f_qt):
                return contact.jacobian(q_ref + np.asarray(q), q_t, f_q, f_qt)

            zero = exu.MatrixContainer()
            zero.SetWithSparseMatrixCSR(nq, nq, [[0, 0, 0.0]], useDenseMatrix=False)
            self.contact_object = mbs.AddObject(eii.ObjectGenericODE2(
                name=f"{self.name}_contact", nodeNumbers=[self.node_rigid, self.node_modal],
                massMatrix=zero, forceUserFunction=uf_force, jacobianUserFunction=uf_jac,
                visualization=eii.VObjectGenericODE2(show=False)))
        self.marker = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=self.node_rigid))
        self.mbs = mbs
        return self.marker

    def attach(self, mbs, foot_marker) -> int:
        """Bond the sole's top to the foot: a rigid ``ObjectJointGeneric`` between
        ``foot_marker`` (a rigid marker at the foot's sole frame, e.g.
        ``MarkerBodyRigid`` or ``MarkerKinematicTreeRigid``) and the sole frame.
        Returns the joint's object number."""
        import exudyn.itemInterface as eii

        if self.mbs is None:
            raise ValueError("add the sole to the system (add_to) before attaching it")
        self.joint = mbs.AddObject(eii.ObjectJointGeneric(
            markerNumbers=[foot_marker, self.marker], constrainedAxes=[1] * 6,
            visualization=eii.VObjectJointGeneric(show=False)))
        return self.joint

    # ------------------------------------------------------------ state access
    def coordinates(self, mbs=None):
        """(q, q_t) of the sole: [p, e, η] (absolute) and their rates."""
        import exudyn as exu

        mbs = mbs or self.mbs
        qr = np.asarray(mbs.GetNodeOutput(self.node_rigid, exu.OutputVariableType.Coordinates), float)
        vr = np.asarray(mbs.GetNodeOutput(self.node_rigid, exu.OutputVariableType.Coordinates_t), float)
        qm = np.asarray(mbs.GetNodeOutput(self.node_modal, exu.OutputVariableType.Coordinates), float)
        vm = np.asarray(mbs.GetNodeOutput(self.node_modal, exu.OutputVariableType.Coordinates_t), float)
        return self.q_ref + np.concatenate([qr, qm]), np.concatenate([vr, vm])

    def pre_step(self, mbs=None, h: float | None = None) -> ContactState:
        """Call once at the start of every step (of length ``h`` s, default
        ``step_size``): the anchor update of the tangential law and, with the
        "linearized" scheme, the step's linear contact force. Returns the contact
        state at the step start."""
        t0 = time.perf_counter()
        mbs = mbs or self.mbs
        q, q_t = self.coordinates(mbs)
        st = self.contact.update_anchors(q, q_t)
        if self.cfg.scheme == "linearized":
            h = self.step_size if h is None else float(h)
            Q0, K, D = self.contact.linearize(q, q_t, h)
            qn = q - self.q_ref  # the nodes' ODE2 coordinates
            obj = self.contact_object
            mbs.SetObjectParameter(obj, "stiffnessMatrix", K)
            mbs.SetObjectParameter(obj, "dampingMatrix", D)
            mbs.SetObjectParameter(obj, "forceVector", (Q0 + K @ qn + D @ q_t).tolist())
            st = self.contact.frozen["start"]
        self.t_pre_step += time.perf_counter() - t0
        return st

    def contact_state(self, mbs=None) -> ContactState:
        """The patch forces acting now (with the "linearized" scheme: those of the
        current step's linear law, i.e. what the sole receives)."""
        q, q_t = self.coordinates(mbs)
        if self.cfg.scheme == "linearized" and self.contact.frozen is not None:
            return self.contact.evaluate_frozen(q, q_t)
        return self.contact.evaluate(q, q_t)[0]

    def contact_wrench(self, mbs=None, point=None) -> np.ndarray:
        """Total ground wrench on the sole [F, τ] (world axes, N, N·m), moment at
        ``point`` (default: the sole-frame origin)."""
        q, _ = self.coordinates(mbs)
        st = self.contact_state(mbs)
        c = q[:3] if point is None else np.asarray(point, float)
        F = st.force.sum(axis=0)
        tau = _cross_rows(st.x - c, st.force).sum(axis=0)
        return np.concatenate([F, tau])

    def deformed_nodes(self, mbs=None) -> np.ndarray:
        """(n, 3) current world positions of all mesh nodes, m."""
        q, _ = self.coordinates(mbs)
        R = ep_rotation(q[3:7])
        u = (self.modes.Phi @ q[7:]).reshape(-1, 3)
        return q[:3] + (self.modes.nodes + u) @ R.T

    def bottom_penetration(self, mbs=None) -> np.ndarray:
        """(nb,) penetration of every bottom node into the terrain, m (> 0 = inside)."""
        x = self.deformed_nodes(mbs)[self.modes.bottom]
        h, n = self.contact.height_normal(x)
        return (h - x[:, 2]) * n[:, 2]

    def write_vtk(self, path, mbs=None) -> str:
        """Write the deformed sole (hexahedra, displacement point data) to ``path``
        (.vtu / .vtk via meshio), atomically."""
        import meshio
        from skfem.io.meshio import to_meshio

        x = self.deformed_nodes(mbs)
        q, _ = self.coordinates(mbs)
        R = ep_rotation(q[3:7])
        u_local = (self.modes.Phi @ q[7:]).reshape(-1, 3)
        mm = to_meshio(self.modes.mesh)
        out = meshio.Mesh(points=x, cells=mm.cells,
                          point_data={"displacement_sole_frame": u_local,
                                      "displacement_world": u_local @ R.T})
        from sole_fem.atomic import atomic_path

        path = os.fspath(path)
        with atomic_path(path, suffix=os.path.splitext(path)[1] or ".vtu") as tmp:
            meshio.write(tmp, out)
        return path


def write_pvd(path, entries) -> str:
    """Write a ParaView collection ``path`` (.pvd) of ``entries`` = [(time s, file,
    part)] (files relative to the .pvd's folder), atomically: ParaView then plays
    the deformed soles as one time series."""
    from xml.sax.saxutils import quoteattr

    from sole_fem.atomic import write_text

    rows = "\n".join(f'    <DataSet timestep="{float(t):.6f}" part="{int(k)}" file={quoteattr(os.fspath(f))}/>'
                     for t, f, k in entries)
    text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
            f"{rows}\n  </Collection>\n</VTKFile>\n")
    return str(write_text(path, text))


# ------------------------------------------------------------------------ rig
@dataclass
class RigResult:
    """Outcome of :meth:`SoleRig.run` (SI units; world axes).

    Attributes:
        t: (k,) sample times, s; frame: (k, 6) sole-frame pose offset from its
            unloaded rest pose [p − p0, rotation vector], m / rad;
        force: (k, 3) total ground force on the sole, N; cop: (k, 2) CoP in the
            ground plane, m; max_penetration: (k,) deepest bottom-node penetration, m;
        n_active, n_slipping: (k,) patches in contact / slipping;
        load: (6,) external wrench on the block [F, τ] besides gravity;
        expected_fz: the vertical force the ground must carry in equilibrium, N;
        wall_time_s: simulation wall time; sim_time_s: simulated time; rtf; steps;
        n_modes, n_patches; force_calls, jacobian_calls: contact user-function calls.
    """

    t: np.ndarray
    frame: np.ndarray
    force: np.ndarray
    cop: np.ndarray
    max_penetration: np.ndarray
    n_active: np.ndarray
    n_slipping: np.ndarray
    load: np.ndarray
    expected_fz: float
    wall_time_s: float
    sim_time_s: float
    steps: int
    n_modes: int
    n_patches: int
    force_calls: int
    jacobian_calls: int

    @property
    def rtf(self) -> float:
        return self.sim_time_s / self.wall_time_s

    def final(self, window: float = 0.1) -> dict:
        """Means over the last ``window`` s."""
        sel = self.t >= self.t[-1] - window
        return {"frame": self.frame[sel].mean(axis=0), "force": self.force[sel].mean(axis=0),
                "cop": self.cop[sel].mean(axis=0)}


class SoleRig:
    """Standalone rig: one FFRF sole on a terrain under a rigid block (the foot) of
    mass ``block_mass`` (default F_z0 / g, so the block weighs M g / 2 with M = 39 kg)
    joined rigidly to the sole frame; an optional constant external wrench ``load`` =
    [F, τ] (N, N·m, world axes, moment about the sole-frame origin at rest) on the
    block, ramped in over ``ramp`` s.

    The unloaded sole starts just touching the terrain (as in ``sole_fem.contact``).
    """

    def __init__(self, cfg: FFRFSoleConfig | None = None, modes: SoleModes | None = None,
                 ground=None, block_mass: float | None = None, load=None, ramp: float = 0.2,
                 vtk_dir=None, vtk_every: int = 0):
        self.cfg = cfg or FFRFSoleConfig()
        self.sole = FFRFSole(self.cfg, modes=modes, ground=ground, name="rig_sole")
        self.block_mass = 39.0 / 2 if block_mass is None else float(block_mass)
        if not math.isfinite(self.block_mass) or self.block_mass <= 0:
            raise ValueError(f"block_mass must be > 0 kg, got {block_mass!r}")
        self.load = np.zeros(6) if load is None else np.asarray(load, float)
        if self.load.shape != (6,) or not np.all(np.isfinite(self.load)):
            raise ValueError("load must be 6 finite numbers [Fx, Fy, Fz, tx, ty, tz] (N, N m)")
        if not (ramp > 0):
            raise ValueError(f"ramp must be > 0 s, got {ramp!r}")
        self.ramp = float(ramp)
        if isinstance(vtk_every, bool) or not isinstance(vtk_every, (int, np.integer)) or vtk_every < 0:
            raise ValueError(f"vtk_every must be an integer ≥ 0 (steps), got {vtk_every!r}")
        self.vtk_dir, self.vtk_every = vtk_dir, int(vtk_every)

    def run(self, t_end: float = 1.0, h: float = 1e-3, sample_every: int = 10,
            progress: bool = False) -> RigResult:
        import time

        import exudyn as exu
        import exudyn.itemInterface as eii
        from exudyn.utilities import InertiaCuboid

        if not (t_end > 0 and h > 0 and t_end >= h):
            raise ValueError(f"need t_end ≥ h > 0 (s), got t_end={t_end!r}, h={h!r}")
        cfg, sole = self.cfg, self.sole
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        Hs = cfg.thickness
        xb = sole.modes.nodes[sole.modes.bottom]
        gh = sole.ground.height_normal(xb[:, 0], xb[:, 1])[0] if hasattr(sole.ground, "height_normal") \
            else sole.ground.height(xb[:, 0], xb[:, 1])
        hmax = float(np.max(gh))
        p0 = np.array([0.0, 0.0, hmax + Hs])
        g = [0.0, 0.0, -GRAVITY]
        m_sole = sole.add_to(mbs, p0, gravity=g)
        hb = 0.093
        side = [cfg.length, cfg.width, hb]
        inertia = InertiaCuboid(self.block_mass / (side[0] * side[1] * side[2]), side)
        pc = p0 + [0.0, 0.0, hb / 2]
        body = mbs.CreateRigidBody(inertia=inertia, referencePosition=list(pc), gravity=g)
        m_block_bottom = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=[0, 0, -hb / 2]))
        sole.attach(mbs, m_block_bottom)
        del m_sole
        ramp, load = self.ramp, self.load

        def ramp_of(t):
            s = min(max(t / ramp, 0.0), 1.0)
            return s * s * (3 - 2 * s)

        # force and moment about the sole origin ↦ force at the block bottom marker
        lf = mbs.AddLoad(eii.LoadForceVector(markerNumber=m_block_bottom, loadVector=[0, 0, 0],
                                             loadVectorUserFunction=lambda mbs_, t, l: list(ramp_of(t) * load[:3])))
        lt = mbs.AddLoad(eii.LoadTorqueVector(markerNumber=m_block_bottom, loadVector=[0, 0, 0],
                                              loadVectorUserFunction=lambda mbs_, t, l: list(ramp_of(t) * load[3:])))
        mbs.Assemble()
        steps = int(round(t_end / h))
        rec = {k: [] for k in ("t", "frame", "force", "cop", "pen", "act", "slip")}
        counter = {"k": 0}
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=steps, desc="ffrf rig", unit="step")

        def pre_step(mbs_, t):
            k = counter["k"]
            st = sole.pre_step(mbs_, h)
            if k % sample_every == 0:
                q, _ = sole.coordinates(mbs_)
                from scipy.spatial.transform import Rotation

                rv = Rotation.from_matrix(ep_rotation(q[3:7] / np.linalg.norm(q[3:7]))).as_rotvec()
                F = st.force.sum(axis=0)
                cop = (st.force[:, 2] @ st.x[:, :2]) / max(F[2], 1e-12)
                rec["t"].append(t)
                rec["frame"].append(np.concatenate([q[:3] - p0, rv]))
                rec["force"].append(F)
                rec["cop"].append(cop)
                rec["pen"].append(float(np.max(sole.bottom_penetration(mbs_))))
                rec["act"].append(int(st.active.sum()))
                rec["slip"].append(int(st.slipping.sum()))
            if self.vtk_every and self.vtk_dir and k % self.vtk_every == 0:
                sole.write_vtk(os.path.join(os.fspath(self.vtk_dir), f"sole_{k:06d}.vtu"), mbs_)
            counter["k"] = k + 1
            if bar is not None:
                bar.update(1)
            return True

        mbs.SetPreStepUserFunction(pre_step)
        ss = exu.SimulationSettings()
        ss.timeIntegration.numberOfSteps = steps
        ss.timeIntegration.endTime = steps * h
        ss.timeIntegration.generalizedAlpha.spectralRadius = float(getattr(self, "spectral_radius", 0.8))
        ss.timeIntegration.newton.useModifiedNewton = bool(getattr(self, "modified_newton", True))
        ss.timeIntegration.newton.relativeTolerance = float(getattr(self, "newton_tol", 1e-8))
        ss.timeIntegration.verboseMode = int(getattr(self, "verbose", 0))
        ss.solution.file.write = False
        ss.show.computationTime = bool(getattr(self, "show_timers", False))
        ss.show.statistics = bool(getattr(self, "show_timers", False))
        t0 = time.perf_counter()
        ok = mbs.SolveDynamic(ss)
        wall = time.perf_counter() - t0
        if bar is not None:
            bar.close()
        if not ok:
            raise RuntimeError("the FFRF sole rig did not converge")
        expected = self.block_mass * GRAVITY + sole.cms.totalMass * GRAVITY - float(self.load[2])
        self.mbs, self.SC = mbs, SC
        return RigResult(
            t=np.array(rec["t"]), frame=np.array(rec["frame"]), force=np.array(rec["force"]),
            cop=np.array(rec["cop"]), max_penetration=np.array(rec["pen"]),
            n_active=np.array(rec["act"]), n_slipping=np.array(rec["slip"]), load=self.load.copy(),
            expected_fz=expected, wall_time_s=wall, sim_time_s=steps * h, steps=steps,
            n_modes=sole.modes.n_modes, n_patches=sole.modes.n_patches,
            force_calls=sole.contact.n_force_calls, jacobian_calls=sole.contact.n_jac_calls)


# ------------------------------------------------------------ convergence CLI
def write_convergence(rows: list[dict], out_dir) -> tuple[str, str]:
    """Write the :func:`mode_convergence` table as CSV and a PNG plot into ``out_dir``
    (atomically). Returns (csv path, png path)."""
    import csv
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure, write_text

    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    keys = ["patches", "n_eig", "n_modes", "compression_m", "tilt_x_rad", "tilt_y_rad",
            "compression_ratio", "tilt_x_ratio", "tilt_y_ratio", "full_compression_m"]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(keys)
    for r in rows:
        w.writerow(["x".join(map(str, r["patches"])) if k == "patches" else r[k] for k in keys])
    csv_path = os.path.join(out_dir, "ffrf_mode_convergence.csv")
    write_text(csv_path, buf.getvalue())

    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    for ne in sorted({r["n_eig"] for r in rows}):
        sel = sorted((r for r in rows if r["n_eig"] == ne), key=lambda r: r["n_modes"])
        n = [r["n_modes"] for r in sel]
        for key, mk, lab in (("compression_ratio", "o", "compression"), ("tilt_x_ratio", "s", "roll tilt"),
                             ("tilt_y_ratio", "^", "pitch tilt")):
            ax.plot(n, [r[key] for r in sel], marker=mk, ls="-" if ne else "--",
                    label=f"{lab}, {ne} HCB modes")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axhspan(0.9, 1.1, color="0.9", zorder=0)
    ax.set_xlabel("number of modes (3 in-plane + patch + HCB)")
    ax.set_ylabel("reduced / full linear FEM (bonded)")
    ax.set_title("FFRF sole: static response under F_z0 with a 2 cm CoP offset")
    ax.legend(fontsize=7)
    fig.tight_layout()
    png_path = os.path.join(out_dir, "ffrf_mode_convergence.png")
    save_figure(fig, png_path, dpi=120)
    plt.close(fig)
    return csv_path, png_path


def main(argv=None) -> int:
    """``python -m cosim.ffrf_sole [--out DIR]``: the mode-convergence study."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m cosim.ffrf_sole",
                                     description="Mode convergence of the FFRF sole (static "
                                                 "compression and tilt vs the full FEM).")
    parser.add_argument("--out", default="results/ffrf", help="output folder (default: %(default)s)")
    args = parser.parse_args(argv)
    rows = mode_convergence(FFRFSoleConfig(max_pitch=1.0))
    for r in rows:
        print(f"{'x'.join(map(str, r['patches'])):>5} HCB {r['n_eig']:2d} modes {r['n_modes']:3d}: "
              f"compression {r['compression_m'] * 1e3:.4f} mm (x{r['compression_ratio']:.4f}), "
              f"roll x{r['tilt_x_ratio']:.4f}, pitch x{r['tilt_y_ratio']:.4f}")
    csv_path, png_path = write_convergence(rows, args.out)
    print(f"wrote {csv_path} and {png_path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
