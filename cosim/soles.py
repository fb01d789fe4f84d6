"""Simulated soles: grids of unilateral contact points with friction under each foot.

Sole kinds (registry :data:`SOLE_BUILDERS`, chosen by name in
``cosim.simulation.Simulation``; a flexible-multibody ``ffrf`` sole can be
registered later):

``bed`` (default)
    The foam as a bed of contact points calibrated to the FEM (``sole_fem``):
    ``sole_fem.calibration.calibrate_grid`` gives an ``nx × ny`` grid (default 12 × 7,
    pitch 18.7 × 18.6 mm, no coarser than the 10-20 mm gravel stones) with per-point
    normal and tangential springs and stiffness-proportional damping (ζ = 0.1 on the
    nominal vertical mode), plus a Maxwell branch on each normal spring (stiffness
    ``k_m = 0.5 k_n``, relaxation time 0.1 s: the foam's loss factor ≈ 0.15-0.2 from
    5 rad/s up, where a damper alone gives 0.006 at the 5 rad/s body-roll mode; see
    ``sole_fem.calibration``). Each point touches the terrain at the foam bottom
    ``z = -H`` (sole frame). The tangential springs act on the foot at the height
    ``z_t = K6[0, 4] / K6[0, 0]`` (= -H/2 for the default sole): the bonded layer's
    shear centre, read from the FEM's own shear/pitch coupling. With that lever the
    bed's 6×6 stiffness at the sole-frame origin matches the FEM ``K6`` entry by
    entry, couplings included (measured in ``tests/test_soles.py``).
``rigid``
    A rigid foot on the terrain: stiff contact points on a grid that includes the
    footprint's edges (13 × 8, pitch 18.7 × 18.6 mm) at the rigid foot's bottom
    (``z = 0`` of the sole frame), total vertical stiffness 1e7 N/m per foot (a
    0.02 mm static deflection under half the robot's weight), damping ratio 0.5.

Contact law of one point (terrain height ``h`` and unit normal ``n`` at the point's
x, y; ``d = (h - p_z) n_z`` the penetration, normal to the local tangent plane):

- normal: ``f_n = max(0, k_n d - d_n n·v + s)`` along ``n``, only while ``d > 0``,
  with ``s`` the force of the point's Maxwell branch (``k_m``, ``tau_m``; zero when
  ``k_m = 0``). Its state is advanced, like the anchors, once per integration step
  (``update=True``) by the exact solution for a constant depth rate over the step
  ``h``: ``s ← a s + b (d - d_prev)``, ``a = exp(-h/τ_m)``,
  ``b = k_m τ_m (1 - a) / h``; between updates ``s = s_n + b (d - d_n)``, so the
  branch adds ``b`` to the point's normal stiffness in the step's tangent. It is reset
  to 0 when the point leaves the terrain;
- tangential (stick/slip Coulomb with a per-point anchor): when a point comes into
  contact, its anchor is set at its tangential attachment point; while sticking,
  ``f_t = -k_t P (p_t - a) - d_t P v_t`` (``P = I - n nᵀ``); when
  ``|f_t| > mu f_n`` it is scaled to ``mu f_n`` and the anchor is moved so the
  spring alone gives that force (slip). Anchors are advanced only by
  :meth:`SoleContact.evaluate` with ``update=True`` (once per integration step).

:meth:`SoleContact.evaluate` returns per foot the wrench on the foot at the sole
frame origin (world axes) and its tangent stiffness / damping 6×6 (world axes), all
vectorized over both feet (numpy, no Python loop over points).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

GRAVITY = 9.81
DEFAULT_FRICTION = 0.8
RIGID_STIFFNESS = 1.0e7  # N/m per foot (vertical)
RIGID_DAMPING_RATIO = 0.5
RIGID_GRID = (13, 8)


@dataclass
class PointSole:
    """A sole as contact points (sole frame: origin at the centre of the rigid foot's
    bottom face, x forward, z up; SI units).

    kind: registry name. p_normal: (N, 3) points that touch the terrain [m].
    p_tangent: (N, 3) attachment points of the tangential springs [m].
    k_n, k_t: (N,) normal / tangential stiffness [N/m]; d_n, d_t: (N,) damping
    [N·s/m]; mu: Coulomb friction coefficient [-]; length, width: footprint [m];
    thickness: distance from the sole frame down to the contact surface [m].
    k_m: (N,) Maxwell-branch stiffness of the normal springs [N/m] (0: none);
    tau_m: its relaxation time [s].
    """

    kind: str
    p_normal: np.ndarray
    p_tangent: np.ndarray
    k_n: np.ndarray
    k_t: np.ndarray
    d_n: np.ndarray
    d_t: np.ndarray
    mu: float
    length: float
    width: float
    thickness: float
    meta: dict = field(default_factory=dict)
    k_m: np.ndarray = 0.0
    tau_m: float = 0.1

    def __post_init__(self):
        self.p_normal = np.asarray(self.p_normal, dtype=float)
        self.p_tangent = np.asarray(self.p_tangent, dtype=float)
        n = len(self.p_normal)
        if self.p_normal.shape != (n, 3) or self.p_tangent.shape != (n, 3) or n == 0:
            raise ValueError("p_normal and p_tangent must both have shape (N, 3), N >= 1")
        for name in ("k_n", "k_t", "d_n", "d_t", "k_m"):
            v = np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (n,)).copy()
            if not np.all(np.isfinite(v)) or np.any(v < 0):
                raise ValueError(f"{name} must be {n} finite non-negative numbers")
            setattr(self, name, v)
        if not (np.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"friction coefficient mu must be >= 0, got {self.mu!r}")
        if not (np.isfinite(self.tau_m) and self.tau_m > 0):
            raise ValueError(f"tau_m must be a positive time in s, got {self.tau_m!r}")

    @property
    def n_points(self) -> int:
        return len(self.p_normal)

    def stiffness6(self) -> np.ndarray:
        """6×6 stiffness at the sole-frame origin, every point in sticking contact
        with flat ground (order x, y, z, rx, ry, rz; N/m, N/rad, N·m/rad)."""
        return _grid6(self.p_normal, self.p_tangent, self.k_n, self.k_t)

    def damping6(self) -> np.ndarray:
        """6×6 damping at the sole-frame origin (same conditions)."""
        return _grid6(self.p_normal, self.p_tangent, self.d_n, self.d_t)


def _grid6(pn, pt, wn, wt) -> np.ndarray:
    K = np.zeros((6, 6))
    for r, w, rows in ((pn, wn, (2,)), (pt, wt, (0, 1))):
        for i in rows:
            e = np.zeros(3)
            e[i] = 1.0
            b = np.zeros((len(r), 6))
            b[:, i] = 1.0
            b[:, 3:] = np.cross(r, e)
            K += (b * w[:, None]).T @ b
    return K


# --------------------------------------------------------------------- builders
def bed_sole(sole_model=None, nx: int | None = None, ny: int | None = None,
             damping_ratio: float | None = None, mu: float = DEFAULT_FRICTION,
             maxwell_ratio: float | None = None, maxwell_time: float | None = None) -> PointSole:
    """The foam sole as a calibrated bed of contact points (see module docstring);
    ``maxwell_ratio`` / ``maxwell_time``: the normal springs' Maxwell branch
    (default ``sole_fem.calibration``'s; ratio 0 removes it)."""
    from sole_fem import calibration
    from sole_fem.model import SoleModel

    sm = sole_model if sole_model is not None else SoleModel.default()
    if not isinstance(sm, SoleModel):
        raise ValueError(f"sole_model must be a sole_fem.model.SoleModel, got {type(sm).__name__}")
    nx = calibration.DEFAULT_GRID[0] if nx is None else nx
    ny = calibration.DEFAULT_GRID[1] if ny is None else ny
    zeta = calibration.DEFAULT_DAMPING_RATIO if damping_ratio is None else damping_ratio
    beta = calibration.DEFAULT_MAXWELL_RATIO if maxwell_ratio is None else maxwell_ratio
    tau_m = calibration.DEFAULT_MAXWELL_TIME if maxwell_time is None else maxwell_time
    K6 = sm.K6
    # shear centre height from the FEM's x/pitch and y/roll couplings (both ≈ -H/2)
    z_t = 0.5 * (K6[0, 4] / K6[0, 0] - K6[1, 3] / K6[1, 1])
    if not (-sm.thickness <= z_t < 0):
        raise ValueError(f"the sole's K6 gives a shear-centre height {z_t:.4g} m outside "
                         f"[-{sm.thickness}, 0) m")
    # calibrate_grid corrects roll/pitch for the tangential springs' lever "thickness":
    # give it the shear-centre depth, then put the normal contacts at the foam bottom.
    grid = calibration.calibrate_grid(K6, nx, ny, length=sm.length, width=sm.width,
                                      thickness=-z_t, damping_ratio=zeta,
                                      reference_mass=sm.fz0 / GRAVITY, maxwell_ratio=beta,
                                      maxwell_time=tau_m)
    pt = grid.points.copy()
    pn = grid.points.copy()
    pn[:, 2] = -sm.thickness
    return PointSole("bed", pn, pt, grid.k_n, grid.k_t, grid.d_n, grid.d_t, mu, sm.length,
                     sm.width, sm.thickness,
                     meta={"nx": grid.nx, "ny": grid.ny, "pitch": grid.pitch, "z_t": z_t,
                           "tau": grid.tau, "damping_ratio": grid.damping_ratio,
                           "K6_target": np.array(K6)},
                     k_m=grid.k_m, tau_m=grid.tau_m)


def rigid_sole(length: float = 0.224, width: float = 0.13, nx: int = RIGID_GRID[0],
               ny: int = RIGID_GRID[1], stiffness: float = RIGID_STIFFNESS,
               damping_ratio: float = RIGID_DAMPING_RATIO, mu: float = DEFAULT_FRICTION,
               reference_mass: float = 39.0 / 2, sole_model=None) -> PointSole:
    """A rigid foot: stiff points on a grid including the edges, at z = 0."""
    if sole_model is not None:
        length, width = sole_model.length, sole_model.width
    for name, v in (("length", length), ("width", width), ("stiffness", stiffness),
                    ("reference_mass", reference_mass)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive number, got {v!r}")
    if int(nx) < 2 or int(ny) < 2:
        raise ValueError(f"the rigid grid needs nx, ny >= 2, got {nx} x {ny}")
    xs = np.linspace(-length / 2, length / 2, int(nx))
    ys = np.linspace(-width / 2, width / 2, int(ny))
    X, Y = np.meshgrid(xs, ys)
    P = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    n = len(P)
    k = stiffness / n
    omega = np.sqrt(stiffness / reference_mass)
    tau = 2.0 * damping_ratio / omega
    return PointSole("rigid", P, P.copy(), k, 0.5 * k, tau * k, tau * 0.5 * k, mu, length,
                     width, 0.0, meta={"nx": int(nx), "ny": int(ny),
                                       "pitch": (length / (nx - 1), width / (ny - 1)),
                                       "tau": tau, "damping_ratio": damping_ratio})


#: Sole kinds by name: ``builder(sole_model=...) -> PointSole``.
SOLE_BUILDERS = {"bed": bed_sole, "rigid": rigid_sole}


def build_sole(kind: str, sole_model=None, **options) -> PointSole:
    """Build the sole ``kind`` (a key of :data:`SOLE_BUILDERS`)."""
    try:
        builder = SOLE_BUILDERS[kind]
    except (KeyError, TypeError):
        raise ValueError(f"sole kind {kind!r} is unknown; allowed: "
                         f"{', '.join(sorted(SOLE_BUILDERS))}") from None
    return builder(sole_model=sole_model, **options)


# ---------------------------------------------------------------------- contact
@dataclass
class ContactResult:
    """Contact of F feet (world axes; SI units).

    wrench: (F, 6) ``[f; tau]`` the terrain exerts on each foot, moment at the sole
    frame origin. K, D: (F, 6, 6) tangent stiffness / damping of that wrench with
    respect to the sole frame's pose / twist ``[p; theta]``, ``[v; omega]``
    (restoring sign: ``d wrench = -K d pose - D d twist``). points: (F, 3, N)
    contact points (world); forces: (F, 3, N) force at each point; active: (F, N)
    points in contact; cop: (F, 3) centre of pressure on the terrain (force-
    weighted mean of the loaded points; NaN when unloaded).
    """

    wrench: np.ndarray
    K: np.ndarray
    D: np.ndarray
    points: np.ndarray
    forces: np.ndarray
    active: np.ndarray
    cop: np.ndarray


class SoleContact:
    """The contact of ``n_feet`` identical soles with a terrain height field,
    with the per-point friction anchors and Maxwell-branch forces as state.
    ``step_size``: the integration step h [s] between ``update=True`` calls (the
    Maxwell branch's update uses it)."""

    def __init__(self, sole: PointSole, terrain, n_feet: int = 2, compiled: bool | None = None,
                 step_size: float = 1.0e-3):
        if not (np.isfinite(step_size) and step_size > 0):
            raise ValueError(f"step_size must be a positive time in s, got {step_size!r}")
        self.sole = sole
        self.terrain = terrain
        self.n_feet = int(n_feet)
        N = sole.n_points
        self.Pn = sole.p_normal.T.copy()  # (3, N)
        self.Pt = sole.p_tangent.T.copy()
        self.kn, self.kt, self.dn, self.dt = sole.k_n, sole.k_t, sole.d_n, sole.d_t
        self.anchors = np.full((self.n_feet, 3, N), np.nan)
        # Maxwell branch of the normal springs: force s [N] and depth at the last update
        self.step_size = float(step_size)
        self.maxwell = bool(np.any(sole.k_m > 0))
        a = float(np.exp(-self.step_size / sole.tau_m))
        self._ma = np.full(N, a)
        self._mb = sole.k_m * sole.tau_m * (1.0 - a) / self.step_size
        self.branch = np.zeros((self.n_feet, N))
        self.depth_prev = np.full((self.n_feet, N), np.nan)
        self._same_points = bool(np.allclose(self.Pn, self.Pt))
        self._kt_safe = np.where(self.kt > 0, self.kt, 1.0)
        # terrain parameters of the compiled kernel (flat plane or 1-mm grid)
        from cosim.terrain import GridHeightField

        self._kflat = bool(getattr(terrain, "flat", False))
        if self._kflat:
            self._kgrid, self._kx0, self._ky0, self._kdx = np.zeros((2, 2)), 0.0, 0.0, 1.0
            self._kz0 = float(terrain.z0)
        elif isinstance(terrain, GridHeightField):
            self._kgrid, self._kx0, self._ky0, self._kdx = terrain.z, terrain.x0, terrain.y0, terrain.dx
            self._kz0 = 0.0
        else:
            self._kgrid = None
        can = _kernel is not None and (self._kflat or self._kgrid is not None)
        if compiled and not can:
            raise ValueError("the compiled contact kernel needs numba and a flat or grid terrain")
        self.compiled = can if compiled is None else bool(compiled)

    def reset(self) -> None:
        self.anchors[:] = np.nan
        self.branch[:] = 0.0
        self.depth_prev[:] = np.nan

    def evaluate(self, R: np.ndarray, p: np.ndarray, v: np.ndarray, w: np.ndarray,
                 update: bool = False, linearize: bool = True) -> ContactResult:
        """Contact of the feet whose sole frames have rotations ``R`` (F, 3, 3),
        origins ``p`` (F, 3), origin velocities ``v`` (F, 3) and angular velocities
        ``w`` (F, 3), all in world axes. ``update``: advance the friction anchors
        (call once per integration step, at its start)."""
        if self.compiled:
            return self._evaluate_compiled(R, p, v, w, update, linearize)
        rn = R @ self.Pn  # (F, 3, N)
        rt = rn if self._same_points else R @ self.Pt
        pn = p[:, :, None] + rn
        pt = pn if self._same_points else p[:, :, None] + rt
        Wx = _skew(w)
        vn = v[:, :, None] + Wx @ rn
        vt = vn if self._same_points else v[:, :, None] + Wx @ rt
        if self.terrain.flat:
            nrm = None
            depth = self.terrain.z0 - pn[:, 2]
            vdotn = vn[:, 2]
        else:
            h, nrm = self.terrain.height_normal(pn[:, 0], pn[:, 1])  # (F, N), (3, F, N)
            nrm = nrm.transpose(1, 0, 2)  # (F, 3, N)
            depth = (h - pn[:, 2]) * nrm[:, 2]
            vdotn = _dot(vn, nrm)
        fn = self.kn * depth - self.dn * vdotn
        kn_eff = None
        if self.maxwell:
            touch = depth > 0.0
            if update:
                dd = np.where(np.isnan(self.depth_prev), 0.0, depth - self.depth_prev)
                self.branch = np.where(touch, self._ma * self.branch + self._mb * dd, 0.0)
                self.depth_prev = np.where(touch, depth, np.nan)
                live = touch
                fn = fn + self.branch
            else:
                live = touch & ~np.isnan(self.depth_prev)
                fn = fn + np.where(live, self.branch + self._mb * (depth - self.depth_prev), 0.0)
            kn_eff = self.kn + self._mb * live
        active = (depth > 0.0) & (fn > 0.0)
        fn = fn * active
        # tangential stick/slip with anchors
        A = self.anchors
        new = active & np.isnan(A[:, 0])
        A_eff = np.where(new[:, None, :], pt, A)
        u = pt - A_eff
        if nrm is None:
            ft = -self.kt * u - self.dt * vt
            ft[:, 2] = 0.0
        else:
            ut = u - _dot(u, nrm)[:, None] * nrm
            vtt = vt - _dot(vt, nrm)[:, None] * nrm
            ft = -self.kt * ut - self.dt * vtt
        ft = np.where(active[:, None, :], ft, 0.0)
        if nrm is None:
            ftn = np.hypot(ft[:, 0], ft[:, 1])
        else:
            ftn = np.sqrt(_dot(ft, ft))
        lim = self.sole.mu * fn
        slip = ftn > lim
        if slip.any():
            ft = ft * np.where(slip, lim / np.maximum(ftn, 1e-300), 1.0)[:, None, :]
        if update:
            A_new = np.where(slip[:, None, :], pt + ft / self._kt_safe, A_eff)
            self.anchors = np.where(active[:, None, :], A_new, np.nan)
        if nrm is None:
            fnv = np.zeros_like(rn)
            fnv[:, 2] = fn
        else:
            fnv = fn[:, None, :] * nrm
        forces = fnv + ft
        # wrench at the sole origin: moments from C = Σ r fᵀ
        C = rn @ fnv.transpose(0, 2, 1) + rt @ ft.transpose(0, 2, 1)
        wrench = np.empty((self.n_feet, 6))
        wrench[:, 0:3] = forces.sum(axis=2)
        wrench[:, 3] = C[:, 1, 2] - C[:, 2, 1]
        wrench[:, 4] = C[:, 2, 0] - C[:, 0, 2]
        wrench[:, 5] = C[:, 0, 1] - C[:, 1, 0]
        fz = wrench[:, 2] if nrm is None else forces[:, 2].sum(axis=1)
        loaded = fz > 0
        cop = (pn @ forces[:, 2, :, None])[:, :, 0] / np.where(loaded, fz, 1.0)[:, None]
        if not loaded.all():
            cop[~loaded] = np.nan
        K = D = None
        if linearize:
            K, D = self._tangent(rn, rt, nrm, active, slip, kn_eff)
        return ContactResult(wrench, K, D, pn, forces, active, cop)

    def _evaluate_compiled(self, R, p, v, w, update, linearize):
        F, N = self.n_feet, self.sole.n_points
        wrench = np.empty((F, 6))
        K = np.empty((F, 6, 6))
        D = np.empty((F, 6, 6))
        pn = np.empty((F, 3, N))
        forces = np.empty((F, 3, N))
        active = np.empty((F, N), dtype=np.bool_)
        cop = np.empty((F, 3))
        _kernel(np.ascontiguousarray(R, dtype=float), np.ascontiguousarray(p, dtype=float),
                np.ascontiguousarray(v, dtype=float), np.ascontiguousarray(w, dtype=float),
                self.Pn, self.Pt, self.kn, self.kt, self.dn, self.dt, float(self.sole.mu),
                self.anchors, self.maxwell, self._ma, self._mb, self.branch, self.depth_prev,
                bool(update), bool(linearize), self._kflat, self._kz0,
                self._kgrid, self._kx0, self._ky0, self._kdx, wrench, K, D, pn, forces,
                active, cop)
        if not linearize:
            K = D = None
        return ContactResult(wrench, K, D, pn, forces, active, cop)

    def _tangent(self, rn, rt, nrm, active, slip, kn_eff=None):
        """6×6 tangent stiffness and damping per foot (see ContactResult);
        ``kn_eff`` (F, N): normal stiffness including the Maxwell branch's ``b``.

        Columns of Y: normal ``b = [n; rn×n]`` (weight k_n), tangential
        ``g_j = [e_j; rt×e_j]`` (weight k_t, j = x, y, z) and ``c = [n; rt×n]``
        (weight -k_t), since ``GᵀPG = Σ_j g_j g_jᵀ - c cᵀ``; on flat ground
        (n = e_z) this reduces to b, g_x, g_y."""
        F, _, N = rn.shape
        rx, ry, rz = rt[:, 0], rt[:, 1], rt[:, 2]
        ncol = 3 if nrm is None else 5
        Y = np.zeros((F, 6, ncol * N))
        s0, s1, s2 = slice(0, N), slice(N, 2 * N), slice(2 * N, 3 * N)
        if nrm is None:
            Y[:, 2, s0] = 1.0
            Y[:, 3, s0] = rn[:, 1]
            Y[:, 4, s0] = -rn[:, 0]
        else:
            Y[:, 0:3, s0] = nrm
            Y[:, 3:6, s0] = _cross(rn, nrm)
        Y[:, 0, s1] = 1.0
        Y[:, 4, s1] = rz
        Y[:, 5, s1] = -ry
        Y[:, 1, s2] = 1.0
        Y[:, 3, s2] = -rz
        Y[:, 5, s2] = rx
        an = active * 1.0
        st = (active & ~slip) * 1.0
        kn = an * (self.kn if kn_eff is None else kn_eff)
        kt, dn, dt = st * self.kt, an * self.dn, st * self.dt
        if nrm is None:
            wk = np.concatenate([kn, kt, kt], axis=1)
            wd = np.concatenate([dn, dt, dt], axis=1)
        else:
            s3, s4 = slice(3 * N, 4 * N), slice(4 * N, 5 * N)
            Y[:, 2, s3] = 1.0
            Y[:, 3, s3] = ry
            Y[:, 4, s3] = -rx
            Y[:, 0:3, s4] = nrm
            Y[:, 3:6, s4] = _cross(rt, nrm)
            wk = np.concatenate([kn, kt, kt, kt, -kt], axis=1)
            wd = np.concatenate([dn, dt, dt, dt, -dt], axis=1)
        Yt = Y.transpose(0, 2, 1)
        K = (Y * wk[:, None, :]) @ Yt
        D = (Y * wd[:, None, :]) @ Yt
        return K, D


def _skew(w: np.ndarray) -> np.ndarray:
    """(F, 3) -> (F, 3, 3) cross-product matrices."""
    S = np.zeros((len(w), 3, 3))
    S[:, 0, 1] = -w[:, 2]
    S[:, 0, 2] = w[:, 1]
    S[:, 1, 0] = w[:, 2]
    S[:, 1, 2] = -w[:, 0]
    S[:, 2, 0] = -w[:, 1]
    S[:, 2, 1] = w[:, 0]
    return S


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot of (F, 3, N) arrays -> (F, N)."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of (F, 3, N) arrays along axis 1."""
    c = np.empty(np.broadcast_shapes(a.shape, b.shape))
    c[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    c[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    c[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return c


# ------------------------------------------------------------ compiled contact kernel
# The same contact law as SoleContact.evaluate (numpy), written as loops for numba:
# one call per integration step instead of ~60 numpy calls (tests compare the two).
try:  # pragma: no cover - exercised when numba is installed (a declared dependency)
    import numba as _numba

    _njit = _numba.njit(cache=True, fastmath=False, nogil=True)
except Exception:  # pragma: no cover
    _njit = None


def _kernel_py(R, p, v, w, Pn, Pt, kn, kt, dn, dt, mu, anchors, maxwell, ma, mb, sm, dprev,
               update, linearize,
               flat, z0, grid, x0, y0, dxg, wrench, K, D, pn_out, forces, active, cop):
    F = R.shape[0]
    N = Pn.shape[1]
    nxg = grid.shape[0]
    nyg = grid.shape[1]
    for f in range(F):
        for a in range(6):
            wrench[f, a] = 0.0
            for b in range(6):
                K[f, a, b] = 0.0
                D[f, a, b] = 0.0
        czx = 0.0
        czy = 0.0
        czz = 0.0
        fzs = 0.0
        for i in range(N):
            rn0 = R[f, 0, 0] * Pn[0, i] + R[f, 0, 1] * Pn[1, i] + R[f, 0, 2] * Pn[2, i]
            rn1 = R[f, 1, 0] * Pn[0, i] + R[f, 1, 1] * Pn[1, i] + R[f, 1, 2] * Pn[2, i]
            rn2 = R[f, 2, 0] * Pn[0, i] + R[f, 2, 1] * Pn[1, i] + R[f, 2, 2] * Pn[2, i]
            rt0 = R[f, 0, 0] * Pt[0, i] + R[f, 0, 1] * Pt[1, i] + R[f, 0, 2] * Pt[2, i]
            rt1 = R[f, 1, 0] * Pt[0, i] + R[f, 1, 1] * Pt[1, i] + R[f, 1, 2] * Pt[2, i]
            rt2 = R[f, 2, 0] * Pt[0, i] + R[f, 2, 1] * Pt[1, i] + R[f, 2, 2] * Pt[2, i]
            px = p[f, 0] + rn0
            py = p[f, 1] + rn1
            pz = p[f, 2] + rn2
            pn_out[f, 0, i] = px
            pn_out[f, 1, i] = py
            pn_out[f, 2, i] = pz
            tx = p[f, 0] + rt0
            ty = p[f, 1] + rt1
            tz = p[f, 2] + rt2
            vnx = v[f, 0] + w[f, 1] * rn2 - w[f, 2] * rn1
            vny = v[f, 1] + w[f, 2] * rn0 - w[f, 0] * rn2
            vnz = v[f, 2] + w[f, 0] * rn1 - w[f, 1] * rn0
            vtx = v[f, 0] + w[f, 1] * rt2 - w[f, 2] * rt1
            vty = v[f, 1] + w[f, 2] * rt0 - w[f, 0] * rt2
            vtz = v[f, 2] + w[f, 0] * rt1 - w[f, 1] * rt0
            if flat:
                h = z0
                n0 = 0.0
                n1 = 0.0
                n2 = 1.0
            else:
                uu = (px - x0) / dxg
                vv = (py - y0) / dxg
                uu = min(max(uu, 0.0), nxg - 1.000001)
                vv = min(max(vv, 0.0), nyg - 1.000001)
                ii = int(uu)
                jj = int(vv)
                fu = uu - ii
                fv = vv - jj
                z00 = grid[ii, jj]
                z01 = grid[ii, jj + 1]
                z10 = grid[ii + 1, jj]
                z11 = grid[ii + 1, jj + 1]
                ca = z10 - z00
                cb = z01 - z00
                cc = z11 - z10 - z01 + z00
                h = z00 + ca * fu + cb * fv + cc * fu * fv
                hx = (ca + cc * fv) / dxg
                hy = (cb + cc * fu) / dxg
                inv = 1.0 / np.sqrt(1.0 + hx * hx + hy * hy)
                n0 = -hx * inv
                n1 = -hy * inv
                n2 = inv
            depth = (h - pz) * n2
            vdn = vnx * n0 + vny * n1 + vnz * n2
            fn = kn[i] * depth - dn[i] * vdn
            kni = kn[i]
            if maxwell:
                dp = dprev[f, i]
                if depth > 0.0:
                    if update:
                        snew = ma[i] * sm[f, i]
                        if not np.isnan(dp):
                            snew += mb[i] * (depth - dp)
                        sm[f, i] = snew
                        dprev[f, i] = depth
                        fn += snew
                        kni += mb[i]
                    elif not np.isnan(dp):
                        fn += sm[f, i] + mb[i] * (depth - dp)
                        kni += mb[i]
                elif update:
                    sm[f, i] = 0.0
                    dprev[f, i] = np.nan
            act = depth > 0.0 and fn > 0.0
            active[f, i] = act
            if not act:
                fn = 0.0
                for c in range(3):
                    forces[f, c, i] = 0.0
                if update:
                    anchors[f, 0, i] = np.nan
                    anchors[f, 1, i] = np.nan
                    anchors[f, 2, i] = np.nan
                continue
            if np.isnan(anchors[f, 0, i]):
                ax, ay, az = tx, ty, tz
            else:
                ax, ay, az = anchors[f, 0, i], anchors[f, 1, i], anchors[f, 2, i]
            ux = tx - ax
            uy = ty - ay
            uz = tz - az
            if flat:
                ftx = -kt[i] * ux - dt[i] * vtx
                fty = -kt[i] * uy - dt[i] * vty
                ftz = 0.0
            else:
                un = ux * n0 + uy * n1 + uz * n2
                vtn = vtx * n0 + vty * n1 + vtz * n2
                ftx = -kt[i] * (ux - un * n0) - dt[i] * (vtx - vtn * n0)
                fty = -kt[i] * (uy - un * n1) - dt[i] * (vty - vtn * n1)
                ftz = -kt[i] * (uz - un * n2) - dt[i] * (vtz - vtn * n2)
            ftn = np.sqrt(ftx * ftx + fty * fty + ftz * ftz)
            lim = mu * fn
            slip = ftn > lim
            if slip:
                s = lim / max(ftn, 1e-300)
                ftx *= s
                fty *= s
                ftz *= s
            if update:
                if slip and kt[i] > 0.0:
                    anchors[f, 0, i] = tx + ftx / kt[i]
                    anchors[f, 1, i] = ty + fty / kt[i]
                    anchors[f, 2, i] = tz + ftz / kt[i]
                else:
                    anchors[f, 0, i] = ax
                    anchors[f, 1, i] = ay
                    anchors[f, 2, i] = az
            fnx = fn * n0
            fny = fn * n1
            fnz = fn * n2
            forces[f, 0, i] = fnx + ftx
            forces[f, 1, i] = fny + fty
            forces[f, 2, i] = fnz + ftz
            wrench[f, 0] += fnx + ftx
            wrench[f, 1] += fny + fty
            wrench[f, 2] += fnz + ftz
            wrench[f, 3] += rn1 * fnz - rn2 * fny + rt1 * ftz - rt2 * fty
            wrench[f, 4] += rn2 * fnx - rn0 * fnz + rt2 * ftx - rt0 * ftz
            wrench[f, 5] += rn0 * fny - rn1 * fnx + rt0 * fty - rt1 * ftx
            fzi = fnz + ftz
            czx += px * fzi
            czy += py * fzi
            czz += pz * fzi
            fzs += fzi
            if linearize:
                # normal: b = [n; rn x n], weight k_n / d_n
                b3 = rn1 * n2 - rn2 * n1
                b4 = rn2 * n0 - rn0 * n2
                b5 = rn0 * n1 - rn1 * n0
                bb = (n0, n1, n2, b3, b4, b5)
                for a in range(6):
                    for c in range(6):
                        K[f, a, c] += kni * bb[a] * bb[c]
                        D[f, a, c] += dn[i] * bb[a] * bb[c]
                if not slip:
                    # tangential: G^T G - c c^T, c = [n; rt x n]
                    r2 = rt0 * rt0 + rt1 * rt1 + rt2 * rt2
                    c3 = rt1 * n2 - rt2 * n1
                    c4 = rt2 * n0 - rt0 * n2
                    c5 = rt0 * n1 - rt1 * n0
                    cv = (n0, n1, n2, c3, c4, c5)
                    # skew [rt]x
                    S = ((0.0, -rt2, rt1), (rt2, 0.0, -rt0), (-rt1, rt0, 0.0))
                    rr = (rt0, rt1, rt2)
                    for a in range(3):
                        K[f, a, a] += kt[i]
                        D[f, a, a] += dt[i]
                        for c in range(3):
                            K[f, a, 3 + c] -= kt[i] * S[a][c]
                            D[f, a, 3 + c] -= dt[i] * S[a][c]
                            K[f, 3 + a, c] += kt[i] * S[a][c]
                            D[f, 3 + a, c] += dt[i] * S[a][c]
                            g = -rr[a] * rr[c]
                            if a == c:
                                g += r2
                            K[f, 3 + a, 3 + c] += kt[i] * g
                            D[f, 3 + a, 3 + c] += dt[i] * g
                    for a in range(6):
                        for c in range(6):
                            K[f, a, c] -= kt[i] * cv[a] * cv[c]
                            D[f, a, c] -= dt[i] * cv[a] * cv[c]
        if fzs > 0.0:
            cop[f, 0] = czx / fzs
            cop[f, 1] = czy / fzs
            cop[f, 2] = czz / fzs
        else:
            cop[f, 0] = np.nan
            cop[f, 1] = np.nan
            cop[f, 2] = np.nan


_kernel = _njit(_kernel_py) if _njit is not None else None
