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

Contact patches. Each point of a sole stands for a *patch*: the bed's points for
their grid cells (``patch = pitch``), whose contact is integrated over the cell's
area by ``cosim.patch_quadrature`` (midpoint rule on ``n_sub`` = 5 × 5 sub-points,
3.7 mm apart, below the 10-20 mm stones: a stone between two cell centres still
presses on the cell); the rigid sole's points are single points (``n_sub = 1 × 1``).
The normal springs, dampers and Maxwell branches are spread evenly over the patch's
sub-points (weight ``w_s = 1/S`` each); the tangential spring (and its friction
anchor) stays one per patch. The patch count, hence the contact wrench's 6
generalized forces per foot, is unchanged; only the terrain is sampled finer.
``bed_sole`` counts the patches' own second moments of area in its calibration, so
the bed still matches the FEM's K6 in full contact.

Contact law of one patch ``i`` (terrain height ``h`` and unit normal ``n`` at each
sub-point's x, y; ``d_s = (h - p_z) n_z`` its penetration, normal to the local
tangent plane):

- normal, per sub-point: ``f_s = max(0, w_s (k_n d_s - d_n n·v_s) + s_s)`` along
  ``n_s``, only while ``d_s > 0``, with ``s_s`` the force of the sub-point's share of
  the Maxwell branch (``w_s k_m``, ``tau_m``; zero when ``k_m = 0``). Its state is
  advanced, like the anchors, once per integration step (``update=True``) by the
  exact solution for a constant depth rate over the step ``h``:
  ``s ← a s + b (d - d_prev)``, ``a = exp(-h/τ_m)``, ``b = w_s k_m τ_m (1 - a) / h``;
  between updates ``s = s_n + b (d - d_n)``, so the branch adds ``b`` to the
  sub-point's normal stiffness in the step's tangent. It is reset to 0 when the
  sub-point leaves the terrain;
- the patch is in contact while any of its sub-points pushes; its normal load is
  ``f_n = Σ f_s`` and its contact normal ``n̄`` the direction of
  ``Σ w_s max(0, d_s) n_s`` (the penetration-weighted mean normal);
- tangential (stick/slip Coulomb with a per-patch anchor): when a patch comes into
  contact, its anchor is set at its tangential attachment point; while sticking,
  ``f_t = -k_t P (p_t - a) - d_t P v_t`` (``P = I - n̄ n̄ᵀ``); when
  ``|f_t| > mu f_n`` it is scaled to ``mu f_n`` and the anchor is moved so the
  spring alone gives that force (slip). Anchors are advanced only by
  :meth:`SoleContact.evaluate` with ``update=True`` (once per integration step).

With one sub-point per patch this is the point-contact law of the first version.

:meth:`SoleContact.evaluate` returns per foot the wrench on the foot at the sole
frame origin (world axes) and its tangent stiffness / damping 6×6 (world axes),
vectorized over both feet (numpy; and a numba kernel, the default, that skips the
patches no terrain can reach: a max-filtered copy of the terrain grid bounds the
height under each patch).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

GRAVITY = 9.81
DEFAULT_FRICTION = 0.8
RIGID_STIFFNESS = 1.0e7  # N/m per foot (vertical)
RIGID_DAMPING_RATIO = 0.5
RIGID_GRID = (13, 8)
#: Sub-points per bed patch (``cosim.patch_quadrature``): 5 × 5 on the default 18.7 ×
#: 18.6 mm cells, 3.7 mm apart. Chosen by the convergence check of
#: ``tests/test_soles.py``: on gravel at the nominal load, per-foot force, moment and
#: CoP within 2 % / 1 mm of 10 × 10 (4 × 4 misses it: up to 2.8 % and 1.1 mm).
BED_SUBDIVISIONS = (5, 5)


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
    patch: (a, b) size of the patch each point stands for [m] (None: points);
    n_sub: (n_x, n_y) sub-points per patch (``cosim.patch_quadrature.midpoint_rule``;
    (1, 1) when ``patch`` is None).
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
    patch: tuple | None = None
    n_sub: tuple = (1, 1)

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
        from cosim.patch_quadrature import PatchRule, midpoint_rule

        if self.patch is None:
            if tuple(self.n_sub) != (1, 1):
                raise ValueError(f"n_sub {self.n_sub!r} needs a patch size (a, b) in m; "
                                 "point contacts have n_sub = (1, 1)")
            self.rule = PatchRule((0.0, 0.0), (1, 1), np.zeros((1, 2)), np.ones(1))
        else:
            self.rule = midpoint_rule(self.patch, self.n_sub)
            self.patch = tuple(self.rule.size)
        self.n_sub = tuple(self.rule.n_sub)

    @property
    def n_points(self) -> int:
        return len(self.p_normal)

    @property
    def n_sub_points(self) -> int:
        """Sub-points per patch, S."""
        return self.rule.n_points

    def sub_points(self) -> np.ndarray:
        """(N, S, 3) the normal contacts' sub-points in the sole frame [m]."""
        o = np.zeros((self.rule.n_points, 3))
        o[:, :2] = self.rule.offsets
        return self.p_normal[:, None, :] + o[None]

    def _sub_weights(self, w):
        return (np.asarray(w)[:, None] * self.rule.weights[None, :]).ravel()

    def stiffness6(self) -> np.ndarray:
        """6×6 stiffness at the sole-frame origin, every sub-point in sticking contact
        with flat ground (order x, y, z, rx, ry, rz; N/m, N/rad, N·m/rad)."""
        return _grid6(self.sub_points().reshape(-1, 3), self.p_tangent,
                      self._sub_weights(self.k_n), self.k_t)

    def damping6(self) -> np.ndarray:
        """6×6 damping at the sole-frame origin (same conditions)."""
        return _grid6(self.sub_points().reshape(-1, 3), self.p_tangent,
                      self._sub_weights(self.d_n), self.d_t)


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
             maxwell_ratio: float | None = None, maxwell_time: float | None = None,
             n_sub=None) -> PointSole:
    """The foam sole as a calibrated bed of contact patches (see module docstring);
    ``maxwell_ratio`` / ``maxwell_time``: the normal springs' Maxwell branch
    (default ``sole_fem.calibration``'s; ratio 0 removes it); ``n_sub``: sub-points
    per patch (default :data:`BED_SUBDIVISIONS`; (1, 1) is the point contact)."""
    from cosim.patch_quadrature import midpoint_rule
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
    n_sub = BED_SUBDIVISIONS if n_sub is None else n_sub
    nx, ny = calibration.grid_count("nx", nx), calibration.grid_count("ny", ny)
    rule = midpoint_rule((sm.length / nx, sm.width / ny), n_sub)
    # calibrate_grid corrects roll/pitch for the tangential springs' lever "thickness":
    # give it the shear-centre depth, then put the normal contacts at the foam bottom.
    grid = calibration.calibrate_grid(K6, nx, ny, length=sm.length, width=sm.width,
                                      thickness=-z_t, damping_ratio=zeta,
                                      reference_mass=sm.fz0 / GRAVITY, maxwell_ratio=beta,
                                      maxwell_time=tau_m, patch_moments=rule.second_moments())
    pt = grid.points.copy()
    pn = grid.points.copy()
    pn[:, 2] = -sm.thickness
    return PointSole("bed", pn, pt, grid.k_n, grid.k_t, grid.d_n, grid.d_t, mu, sm.length,
                     sm.width, sm.thickness,
                     meta={"nx": grid.nx, "ny": grid.ny, "pitch": grid.pitch, "z_t": z_t,
                           "tau": grid.tau, "damping_ratio": grid.damping_ratio,
                           "K6_target": np.array(K6)},
                     k_m=grid.k_m, tau_m=grid.tau_m, patch=grid.pitch, n_sub=rule.n_sub)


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
    with the per-patch friction anchors and per-sub-point Maxwell-branch forces as
    state. ``step_size``: the integration step h [s] between ``update=True`` calls
    (the Maxwell branch's update uses it)."""

    def __init__(self, sole: PointSole, terrain, n_feet: int = 2, compiled: bool | None = None,
                 step_size: float = 1.0e-3):
        if not (np.isfinite(step_size) and step_size > 0):
            raise ValueError(f"step_size must be a positive time in s, got {step_size!r}")
        self.sole = sole
        self.terrain = terrain
        self.n_feet = int(n_feet)
        N = sole.n_points
        S = sole.n_sub_points
        self.n_sub = S
        self.Pn = sole.p_normal.T.copy()  # (3, N) patch centres
        self.Pt = sole.p_tangent.T.copy()
        # sub-points in the sole frame (3, N*S), patch-major
        self.Ps = sole.sub_points().reshape(-1, 3).T.copy()
        self.Ox = np.ascontiguousarray(sole.rule.offsets[:, 0], dtype=float)
        self.Oy = np.ascontiguousarray(sole.rule.offsets[:, 1], dtype=float)
        self.Ws = np.ascontiguousarray(sole.rule.weights, dtype=float)
        self.kn, self.kt, self.dn, self.dt = sole.k_n, sole.k_t, sole.d_n, sole.d_t
        self.anchors = np.full((self.n_feet, 3, N), np.nan)
        # Maxwell branch of the normal springs, per sub-point: force s [N] and depth at
        # the last update
        self.step_size = float(step_size)
        self.maxwell = bool(np.any(sole.k_m > 0))
        a = float(np.exp(-self.step_size / sole.tau_m))
        self._ma = np.full(N, a)
        self._mb = sole.k_m * sole.tau_m * (1.0 - a) / self.step_size  # per patch
        self.branch = np.zeros((self.n_feet, N * S))
        self.depth_prev = np.full((self.n_feet, N * S), np.nan)
        self._kt_safe = np.where(self.kt > 0, self.kt, 1.0)
        # terrain parameters of the compiled kernel (flat plane or 1-mm grid)
        from cosim.terrain import GridHeightField

        self._kflat = bool(getattr(terrain, "flat", False))
        # reach of a patch's sub-points from its centre, in the patch plane [m]
        self._reach = float(np.max(np.hypot(self.Ox, self.Oy))) if S > 1 else 0.0
        if self._kflat:
            self._kgrid, self._kx0, self._ky0, self._kdx = np.zeros((2, 2)), 0.0, 0.0, 1.0
            self._kz0 = float(terrain.z0)
            self._kzmax = np.zeros((2, 2))
        elif isinstance(terrain, GridHeightField):
            self._kgrid, self._kx0, self._ky0, self._kdx = terrain.z, terrain.x0, terrain.y0, terrain.dx
            self._kz0 = 0.0
            self._kzmax = _dilated_heights(terrain, self._reach)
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
        F, N, S = self.n_feet, self.sole.n_points, self.n_sub
        rn = R @ self.Pn  # (F, 3, N) patch centres
        rs = R @ self.Ps  # (F, 3, N S) sub-points
        rt = R @ self.Pt
        pn = p[:, :, None] + rn
        ps = p[:, :, None] + rs
        pt = p[:, :, None] + rt
        Wx = _skew(w)
        vs = v[:, :, None] + Wx @ rs
        vt = v[:, :, None] + Wx @ rt
        if self.terrain.flat:
            nrm = None
            depth = self.terrain.z0 - ps[:, 2]
            vdotn = vs[:, 2]
        else:
            h, nrm = self.terrain.height_normal(ps[:, 0], ps[:, 1])  # (F, NS), (3, F, NS)
            nrm = nrm.transpose(1, 0, 2)  # (F, 3, NS)
            depth = (h - ps[:, 2]) * nrm[:, 2]
            vdotn = _dot(vs, nrm)
        ws = np.tile(self.Ws, N)  # (NS,) weight of each sub-point
        kn_s = np.repeat(self.kn, S) * ws
        dn_s = np.repeat(self.dn, S) * ws
        mb_s = np.repeat(self._mb, S) * ws
        ma_s = np.repeat(self._ma, S)
        fn = kn_s * depth - dn_s * vdotn
        kn_eff = None
        if self.maxwell:
            touch = depth > 0.0
            if update:
                dd = np.where(np.isnan(self.depth_prev), 0.0, depth - self.depth_prev)
                self.branch = np.where(touch, ma_s * self.branch + mb_s * dd, 0.0)
                self.depth_prev = np.where(touch, depth, np.nan)
                live = touch
                fn = fn + self.branch
            else:
                live = touch & ~np.isnan(self.depth_prev)
                fn = fn + np.where(live, self.branch + mb_s * (depth - self.depth_prev), 0.0)
            kn_eff = kn_s + mb_s * live
        act_s = (depth > 0.0) & (fn > 0.0)
        fn = fn * act_s
        if nrm is None:
            fnv_s = np.zeros_like(rs)
            fnv_s[:, 2] = fn
        else:
            fnv_s = fn[:, None, :] * nrm
        # per patch: normal load, force vector and contact normal
        fn_p = fn.reshape(F, N, S).sum(axis=2)
        fnv_p = fnv_s.reshape(F, 3, N, S).sum(axis=3)
        active = fn_p > 0.0
        if nrm is None:
            nbar = None
        else:  # the penetration-weighted mean normal (geometry only, not the damping)
            gv = (np.maximum(depth, 0.0) * ws)[:, None, :] * nrm
            gv = gv.reshape(F, 3, N, S).sum(axis=3)
            nn = np.sqrt(_dot(gv, gv))
            nbar = np.where(active[:, None, :], gv / np.where(nn > 0, nn, 1.0)[:, None, :], 0.0)
            nbar[:, 2] = np.where(active, nbar[:, 2], 1.0)
        # tangential stick/slip with anchors
        A = self.anchors
        new = active & np.isnan(A[:, 0])
        A_eff = np.where(new[:, None, :], pt, A)
        u = pt - A_eff
        if nbar is None:
            ft = -self.kt * u - self.dt * vt
            ft[:, 2] = 0.0
        else:
            ut = u - _dot(u, nbar)[:, None] * nbar
            vtt = vt - _dot(vt, nbar)[:, None] * nbar
            ft = -self.kt * ut - self.dt * vtt
        ft = np.where(active[:, None, :], ft, 0.0)
        if nbar is None:
            ftn = np.hypot(ft[:, 0], ft[:, 1])
        else:
            ftn = np.sqrt(_dot(ft, ft))
        lim = self.sole.mu * fn_p
        slip = ftn > lim
        if slip.any():
            ft = ft * np.where(slip, lim / np.maximum(ftn, 1e-300), 1.0)[:, None, :]
        if update:
            A_new = np.where(slip[:, None, :], pt + ft / self._kt_safe, A_eff)
            self.anchors = np.where(active[:, None, :], A_new, np.nan)
        forces = fnv_p + ft
        # wrench at the sole origin: moments from C = Σ r fᵀ
        C = rs @ fnv_s.transpose(0, 2, 1) + rt @ ft.transpose(0, 2, 1)
        wrench = np.empty((F, 6))
        wrench[:, 0:3] = forces.sum(axis=2)
        wrench[:, 3] = C[:, 1, 2] - C[:, 2, 1]
        wrench[:, 4] = C[:, 2, 0] - C[:, 0, 2]
        wrench[:, 5] = C[:, 0, 1] - C[:, 1, 0]
        fz = wrench[:, 2] if nrm is None else forces[:, 2].sum(axis=1)
        loaded = fz > 0
        mz = (ps @ fnv_s[:, 2, :, None])[:, :, 0] + (pn @ ft[:, 2, :, None])[:, :, 0]
        cop = mz / np.where(loaded, fz, 1.0)[:, None]
        if not loaded.all():
            cop[~loaded] = np.nan
        K = D = None
        if linearize:
            K, D = self._tangent(rs, rt, nrm, nbar, act_s, active & ~slip,
                                 kn_s if kn_eff is None else kn_eff, dn_s)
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
                self.Pn, self.Pt, self.Ox, self.Oy, self.Ws, self.kn, self.kt, self.dn, self.dt,
                float(self.sole.mu), self.anchors, self.maxwell, self._ma, self._mb, self.branch,
                self.depth_prev, bool(update), bool(linearize), self._kflat, self._kz0,
                self._kgrid, self._kx0, self._ky0, self._kdx, self._kzmax, self._reach,
                wrench, K, D, pn, forces, active, cop)
        if not linearize:
            K = D = None
        return ContactResult(wrench, K, D, pn, forces, active, cop)

    def _tangent(self, rs, rt, nrm, nbar, act_s, stick, kn_s, dn_s):
        """6×6 tangent stiffness and damping per foot (see ContactResult).

        Normal part over the sub-points: ``b_s = [n_s; r_s×n_s]`` with weight
        ``kn_s`` (the sub-point's share of k_n, plus its Maxwell branch's ``b`` when
        live) / ``dn_s``. Tangential part per sticking patch, with the patch normal
        n̄: columns ``g_j = [e_j; rt×e_j]`` (weight k_t, j = x, y, z) and
        ``c = [n̄; rt×n̄]`` (weight -k_t), since ``GᵀPG = Σ_j g_j g_jᵀ - c cᵀ``; on
        flat ground (n = e_z) this reduces to b, g_x, g_y."""
        F = rs.shape[0]
        N = rt.shape[2]
        NS = rs.shape[2]
        # normal
        Yn = np.zeros((F, 6, NS))
        if nrm is None:
            Yn[:, 2] = 1.0
            Yn[:, 3] = rs[:, 1]
            Yn[:, 4] = -rs[:, 0]
        else:
            Yn[:, 0:3] = nrm
            Yn[:, 3:6] = _cross(rs, nrm)
        a = act_s * 1.0
        K = (Yn * (a * kn_s)[:, None, :]) @ Yn.transpose(0, 2, 1)
        D = (Yn * (a * dn_s)[:, None, :]) @ Yn.transpose(0, 2, 1)
        # tangential
        rx, ry, rz = rt[:, 0], rt[:, 1], rt[:, 2]
        ncol = 2 if nbar is None else 4
        Y = np.zeros((F, 6, ncol * N))
        s1, s2 = slice(0, N), slice(N, 2 * N)
        Y[:, 0, s1] = 1.0
        Y[:, 4, s1] = rz
        Y[:, 5, s1] = -ry
        Y[:, 1, s2] = 1.0
        Y[:, 3, s2] = -rz
        Y[:, 5, s2] = rx
        st = stick * 1.0
        kt, dt = st * self.kt, st * self.dt
        if nbar is None:
            wk = np.concatenate([kt, kt], axis=1)
            wd = np.concatenate([dt, dt], axis=1)
        else:
            s3, s4 = slice(2 * N, 3 * N), slice(3 * N, 4 * N)
            Y[:, 2, s3] = 1.0
            Y[:, 3, s3] = ry
            Y[:, 4, s3] = -rx
            Y[:, 0:3, s4] = nbar
            Y[:, 3:6, s4] = _cross(rt, nbar)
            wk = np.concatenate([kt, kt, kt, -kt], axis=1)
            wd = np.concatenate([dt, dt, dt, -dt], axis=1)
        Yt = Y.transpose(0, 2, 1)
        K = K + (Y * wk[:, None, :]) @ Yt
        D = D + (Y * wd[:, None, :]) @ Yt
        return K, D


def _dilated_heights(terrain, reach: float) -> np.ndarray:
    """The terrain grid's heights max-filtered over a square window wide enough that
    the value at a patch centre's grid cell bounds the interpolated terrain height
    under every sub-point within ``reach`` [m] of it (two cells of margin for the
    bilinear stencil and the centre's cell)."""
    from scipy.ndimage import maximum_filter

    m = int(np.ceil(reach / terrain.dx)) + 2
    return np.ascontiguousarray(maximum_filter(terrain.z, size=2 * m + 1, mode="nearest"))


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
# A patch whose lowest sub-point lies above the max-filtered terrain height at its
# centre (``zmax``) cannot touch: its sub-points are not evaluated.
try:  # pragma: no cover - exercised when numba is installed (a declared dependency)
    import numba as _numba

    _njit = _numba.njit(cache=True, fastmath=False, nogil=True)
except Exception:  # pragma: no cover
    _njit = None

def _kernel_py(R, p, v, w, Pn, Pt, Ox, Oy, Ws, kn, kt, dn, dt, mu, anchors, maxwell, ma, mb,
               sm, dprev, update, linearize, flat, z0, grid, x0, y0, dxg, zmax, reach,
               wrench, K, D, pn_out, forces, active, cop):
    F = R.shape[0]
    N = Pn.shape[1]
    S = Ws.shape[0]
    nxg = grid.shape[0]
    nyg = grid.shape[1]
    kk = np.empty(21)  # upper triangle of the normal tangent, row by row
    dd = np.empty(21)
    E = np.empty((S, 3))
    WE = np.empty((S, 3))
    idx = 1.0 / dxg
    umax = nxg - 1.000001
    vmax = nyg - 1.000001
    n0 = 0.0
    n1 = 0.0
    n2 = 1.0
    for f in range(F):
        for a in range(6):
            wrench[f, a] = 0.0
            for b in range(6):
                K[f, a, b] = 0.0
                D[f, a, b] = 0.0
        for a in range(21):
            kk[a] = 0.0
            dd[a] = 0.0
        czx = 0.0
        czy = 0.0
        czz = 0.0
        fzs = 0.0
        # sub-point offsets in world axes (E) and their velocities w x E, once per foot
        ex0, ex1, ex2 = R[f, 0, 0], R[f, 1, 0], R[f, 2, 0]
        ey0, ey1, ey2 = R[f, 0, 1], R[f, 1, 1], R[f, 2, 1]
        for s in range(S):
            E[s, 0] = ex0 * Ox[s] + ey0 * Oy[s]
            E[s, 1] = ex1 * Ox[s] + ey1 * Oy[s]
            E[s, 2] = ex2 * Ox[s] + ey2 * Oy[s]
            WE[s, 0] = w[f, 1] * E[s, 2] - w[f, 2] * E[s, 1]
            WE[s, 1] = w[f, 2] * E[s, 0] - w[f, 0] * E[s, 2]
            WE[s, 2] = w[f, 0] * E[s, 1] - w[f, 1] * E[s, 0]
        zspread = reach * np.sqrt(ex2 * ex2 + ey2 * ey2)  # max height change over a patch
        for i in range(N):
            rn0 = R[f, 0, 0] * Pn[0, i] + R[f, 0, 1] * Pn[1, i] + R[f, 0, 2] * Pn[2, i]
            rn1 = R[f, 1, 0] * Pn[0, i] + R[f, 1, 1] * Pn[1, i] + R[f, 1, 2] * Pn[2, i]
            rn2 = R[f, 2, 0] * Pn[0, i] + R[f, 2, 1] * Pn[1, i] + R[f, 2, 2] * Pn[2, i]
            rt0 = R[f, 0, 0] * Pt[0, i] + R[f, 0, 1] * Pt[1, i] + R[f, 0, 2] * Pt[2, i]
            rt1 = R[f, 1, 0] * Pt[0, i] + R[f, 1, 1] * Pt[1, i] + R[f, 1, 2] * Pt[2, i]
            rt2 = R[f, 2, 0] * Pt[0, i] + R[f, 2, 1] * Pt[1, i] + R[f, 2, 2] * Pt[2, i]
            pcx = p[f, 0] + rn0
            pcy = p[f, 1] + rn1
            pcz = p[f, 2] + rn2
            pn_out[f, 0, i] = pcx
            pn_out[f, 1, i] = pcy
            pn_out[f, 2, i] = pcz
            tx = p[f, 0] + rt0
            ty = p[f, 1] + rt1
            tz = p[f, 2] + rt2
            vtx = v[f, 0] + w[f, 1] * rt2 - w[f, 2] * rt1
            vty = v[f, 1] + w[f, 2] * rt0 - w[f, 0] * rt2
            vtz = v[f, 2] + w[f, 0] * rt1 - w[f, 1] * rt0
            vcx = v[f, 0] + w[f, 1] * rn2 - w[f, 2] * rn1
            vcy = v[f, 1] + w[f, 2] * rn0 - w[f, 0] * rn2
            vcz = v[f, 2] + w[f, 0] * rn1 - w[f, 1] * rn0
            # can any sub-point of this patch touch?
            if flat:
                hmax = z0
            else:
                ic = int(min(max((pcx - x0) / dxg, 0.0), nxg - 1.0))
                jc = int(min(max((pcy - y0) / dxg, 0.0), nyg - 1.0))
                hmax = zmax[ic, jc]
            reach_ok = hmax > pcz - zspread
            # normal: per sub-point
            fnp = 0.0  # patch normal load Σ f_s
            fvx = 0.0  # Σ f_s n_s
            fvy = 0.0
            fvz = 0.0
            gx = 0.0  # Σ w_s d_s n_s over the penetrating sub-points: the patch normal
            gy = 0.0
            gz = 0.0
            kni0 = kn[i]
            dni = dn[i]
            mbi = mb[i]
            mai = ma[i]
            for s in range(S):
                q = i * S + s
                if not reach_ok:
                    if maxwell and update:
                        sm[f, q] = 0.0
                        dprev[f, q] = np.nan
                    continue
                rs0 = rn0 + E[s, 0]
                rs1 = rn1 + E[s, 1]
                rs2 = rn2 + E[s, 2]
                pz = pcz + E[s, 2]
                if flat:
                    n0 = 0.0
                    n1 = 0.0
                    n2 = 1.0
                    depth = z0 - pz
                else:
                    # bilinear terrain (cosim.patch_quadrature.sample_grid), with a quick
                    # reject when the four grid heights around the point are all below it
                    uu = min(max((pcx + E[s, 0] - x0) * idx, 0.0), umax)
                    vv = min(max((pcy + E[s, 1] - y0) * idx, 0.0), vmax)
                    ii = int(uu)
                    jj = int(vv)
                    z00 = grid[ii, jj]
                    z01 = grid[ii, jj + 1]
                    z10 = grid[ii + 1, jj]
                    z11 = grid[ii + 1, jj + 1]
                    if max(max(z00, z01), max(z10, z11)) <= pz:
                        depth = 0.0
                    else:
                        fu = uu - ii
                        fv = vv - jj
                        ca = z10 - z00
                        cb = z01 - z00
                        cc = z11 - z10 - z01 + z00
                        h = z00 + ca * fu + cb * fv + cc * fu * fv
                        hx = (ca + cc * fv) * idx
                        hy = (cb + cc * fu) * idx
                        n2 = 1.0 / np.sqrt(1.0 + hx * hx + hy * hy)
                        n0 = -hx * n2
                        n1 = -hy * n2
                        depth = (h - pz) * n2
                if depth <= 0.0:
                    if maxwell and update:
                        sm[f, q] = 0.0
                        dprev[f, q] = np.nan
                    continue
                wq = Ws[s]
                gx += wq * depth * n0
                gy += wq * depth * n1
                gz += wq * depth * n2
                vdn = (vcx + WE[s, 0]) * n0 + (vcy + WE[s, 1]) * n1 + (vcz + WE[s, 2]) * n2
                fn = wq * (kni0 * depth - dni * vdn)
                kni = wq * kni0
                if maxwell:
                    dp = dprev[f, q]
                    mbq = wq * mbi
                    if update:
                        snew = mai * sm[f, q]
                        if not np.isnan(dp):
                            snew += mbq * (depth - dp)
                        sm[f, q] = snew
                        dprev[f, q] = depth
                        fn += snew
                        kni += mbq
                    elif not np.isnan(dp):
                        fn += sm[f, q] + mbq * (depth - dp)
                        kni += mbq
                if fn <= 0.0:
                    continue
                fnx = fn * n0
                fny = fn * n1
                fnz = fn * n2
                fnp += fn
                fvx += fnx
                fvy += fny
                fvz += fnz
                wrench[f, 3] += rs1 * fnz - rs2 * fny
                wrench[f, 4] += rs2 * fnx - rs0 * fnz
                wrench[f, 5] += rs0 * fny - rs1 * fnx
                czx += (pcx + E[s, 0]) * fnz
                czy += (pcy + E[s, 1]) * fnz
                czz += pz * fnz
                fzs += fnz
                if linearize:
                    dnq = wq * dni
                    if flat:
                        # b = [0, 0, 1, rs1, -rs0, 0]: the six non-zero products
                        kk[11] += kni
                        kk[12] += kni * rs1
                        kk[13] -= kni * rs0
                        kk[15] += kni * rs1 * rs1
                        kk[16] -= kni * rs0 * rs1
                        kk[18] += kni * rs0 * rs0
                        dd[11] += dnq
                        dd[12] += dnq * rs1
                        dd[13] -= dnq * rs0
                        dd[15] += dnq * rs1 * rs1
                        dd[16] -= dnq * rs0 * rs1
                        dd[18] += dnq * rs0 * rs0
                    else:
                        # normal: b = [n; rs x n], weight k_n / d_n (upper triangle)
                        b3 = rs1 * n2 - rs2 * n1
                        b4 = rs2 * n0 - rs0 * n2
                        b5 = rs0 * n1 - rs1 * n0
                        bb = (n0, n1, n2, b3, b4, b5)
                        m = 0
                        for a in range(6):
                            for c in range(a, 6):
                                g = bb[a] * bb[c]
                                kk[m] += kni * g
                                dd[m] += dnq * g
                                m += 1
            act = fnp > 0.0
            active[f, i] = act
            if not act:
                for c in range(3):
                    forces[f, c, i] = 0.0
                if update:
                    anchors[f, 0, i] = np.nan
                    anchors[f, 1, i] = np.nan
                    anchors[f, 2, i] = np.nan
                continue
            if flat:
                n0 = 0.0
                n1 = 0.0
                n2 = 1.0
            else:
                inv = 1.0 / np.sqrt(gx * gx + gy * gy + gz * gz)
                n0 = gx * inv
                n1 = gy * inv
                n2 = gz * inv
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
            lim = mu * fnp
            slip = ftn > lim
            if slip:
                s_ = lim / max(ftn, 1e-300)
                ftx *= s_
                fty *= s_
                ftz *= s_
            if update:
                if slip and kt[i] > 0.0:
                    anchors[f, 0, i] = tx + ftx / kt[i]
                    anchors[f, 1, i] = ty + fty / kt[i]
                    anchors[f, 2, i] = tz + ftz / kt[i]
                else:
                    anchors[f, 0, i] = ax
                    anchors[f, 1, i] = ay
                    anchors[f, 2, i] = az
            forces[f, 0, i] = fvx + ftx
            forces[f, 1, i] = fvy + fty
            forces[f, 2, i] = fvz + ftz
            wrench[f, 0] += fvx + ftx
            wrench[f, 1] += fvy + fty
            wrench[f, 2] += fvz + ftz
            wrench[f, 3] += rt1 * ftz - rt2 * fty
            wrench[f, 4] += rt2 * ftx - rt0 * ftz
            wrench[f, 5] += rt0 * fty - rt1 * ftx
            czx += pcx * ftz
            czy += pcy * ftz
            czz += pcz * ftz
            fzs += ftz
            if linearize and not slip:
                # tangential: G^T G - c c^T, c = [n; rt x n]
                r2 = rt0 * rt0 + rt1 * rt1 + rt2 * rt2
                c3 = rt1 * n2 - rt2 * n1
                c4 = rt2 * n0 - rt0 * n2
                c5 = rt0 * n1 - rt1 * n0
                cv = (n0, n1, n2, c3, c4, c5)
                # skew [rt]x
                Sk = ((0.0, -rt2, rt1), (rt2, 0.0, -rt0), (-rt1, rt0, 0.0))
                rr = (rt0, rt1, rt2)
                for a in range(3):
                    K[f, a, a] += kt[i]
                    D[f, a, a] += dt[i]
                    for c in range(3):
                        K[f, a, 3 + c] -= kt[i] * Sk[a][c]
                        D[f, a, 3 + c] -= dt[i] * Sk[a][c]
                        K[f, 3 + a, c] += kt[i] * Sk[a][c]
                        D[f, 3 + a, c] += dt[i] * Sk[a][c]
                        g = -rr[a] * rr[c]
                        if a == c:
                            g += r2
                        K[f, 3 + a, 3 + c] += kt[i] * g
                        D[f, 3 + a, 3 + c] += dt[i] * g
                for a in range(6):
                    for c in range(6):
                        K[f, a, c] -= kt[i] * cv[a] * cv[c]
                        D[f, a, c] -= dt[i] * cv[a] * cv[c]
        if linearize:
            m = 0
            for a in range(6):
                for c in range(a, 6):
                    K[f, a, c] += kk[m]
                    D[f, a, c] += dd[m]
                    if c != a:
                        K[f, c, a] += kk[m]
                        D[f, c, a] += dd[m]
                    m += 1
        if fzs > 0.0:
            cop[f, 0] = czx / fzs
            cop[f, 1] = czy / fzs
            cop[f, 2] = czz / fzs
        else:
            cop[f, 0] = np.nan
            cop[f, 1] = np.nan
            cop[f, 2] = np.nan


_kernel = _njit(_kernel_py) if _njit is not None else None
