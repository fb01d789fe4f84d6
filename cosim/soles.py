"""Simulated soles: grids of unilateral contact points with friction under each foot.

Sole kinds of this module (registry :data:`SOLE_BUILDERS`, chosen by name in
``cosim.simulation.Simulation``; the flexible soles ``ffrf`` and ``modal`` are
``cosim.ffrf_sole``'s, built by the simulation itself):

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

The contact of these points with the terrain (the law, its state, the compiled
kernel): ``cosim.point_contact.PointSoleContact``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

GRAVITY = 9.81
DEFAULT_FRICTION = 0.8
RIGID_STIFFNESS = 1.0e7  # N/m per foot (vertical)
RIGID_DAMPING_RATIO = 0.5
RIGID_GRID = (13, 8)
#: Sub-points per bed patch (``cosim.patch_quadrature``): 5 × 5 on the default 18.7 ×
#: 18.6 mm cells, 3.7 mm apart. Chosen by the convergence check of
#: ``tests/test_point_contact.py``: on gravel at the nominal load, per-foot force, moment and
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
    k_m: np.ndarray = 0.0  # type: ignore[assignment]  # a number is broadcast to (N,) in __post_init__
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
                raise ValueError(
                    f"n_sub {self.n_sub!r} needs a patch size (a, b) in m; point contacts have n_sub = (1, 1)"
                )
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
        return _grid6(self.sub_points().reshape(-1, 3), self.p_tangent, self._sub_weights(self.k_n), self.k_t)

    def damping6(self) -> np.ndarray:
        """6×6 damping at the sole-frame origin (same conditions)."""
        return _grid6(self.sub_points().reshape(-1, 3), self.p_tangent, self._sub_weights(self.d_n), self.d_t)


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
def bed_sole(
    sole_model=None,
    nx: int | None = None,
    ny: int | None = None,
    damping_ratio: float | None = None,
    mu: float = DEFAULT_FRICTION,
    maxwell_ratio: float | None = None,
    maxwell_time: float | None = None,
    n_sub=None,
) -> PointSole:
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
        raise ValueError(f"the sole's K6 gives a shear-centre height {z_t:.4g} m outside [-{sm.thickness}, 0) m")
    n_sub = BED_SUBDIVISIONS if n_sub is None else n_sub
    nx, ny = calibration.grid_count("nx", nx), calibration.grid_count("ny", ny)
    rule = midpoint_rule((sm.length / nx, sm.width / ny), n_sub)
    # calibrate_grid corrects roll/pitch for the tangential springs' lever "thickness":
    # give it the shear-centre depth, then put the normal contacts at the foam bottom.
    grid = calibration.calibrate_grid(
        K6,
        nx,
        ny,
        length=sm.length,
        width=sm.width,
        thickness=-z_t,
        damping_ratio=zeta,
        reference_mass=sm.fz0 / GRAVITY,
        maxwell_ratio=beta,
        maxwell_time=tau_m,
        patch_moments=rule.second_moments(),
    )
    pt = grid.points.copy()
    pn = grid.points.copy()
    pn[:, 2] = -sm.thickness
    return PointSole(
        "bed",
        pn,
        pt,
        grid.k_n,
        grid.k_t,
        grid.d_n,
        grid.d_t,
        mu,
        sm.length,
        sm.width,
        sm.thickness,
        meta={
            "nx": grid.nx,
            "ny": grid.ny,
            "pitch": grid.pitch,
            "z_t": z_t,
            "tau": grid.tau,
            "damping_ratio": grid.damping_ratio,
            "K6_target": np.array(K6),
        },
        k_m=grid.k_m,
        tau_m=grid.tau_m,
        patch=grid.pitch,
        n_sub=rule.n_sub,
    )


def rigid_sole(
    length: float = 0.224,
    width: float = 0.13,
    nx: int = RIGID_GRID[0],
    ny: int = RIGID_GRID[1],
    stiffness: float = RIGID_STIFFNESS,
    damping_ratio: float = RIGID_DAMPING_RATIO,
    mu: float = DEFAULT_FRICTION,
    reference_mass: float = 39.0 / 2,
    sole_model=None,
) -> PointSole:
    """A rigid foot: stiff points on a grid including the edges, at z = 0."""
    if sole_model is not None:
        length, width = sole_model.length, sole_model.width
    for name, v in (("length", length), ("width", width), ("stiffness", stiffness), ("reference_mass", reference_mass)):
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
    kv = np.full(n, k)
    return PointSole(
        "rigid",
        P,
        P.copy(),
        kv,
        0.5 * kv,
        tau * kv,
        tau * 0.5 * kv,
        mu,
        length,
        width,
        0.0,
        meta={
            "nx": int(nx),
            "ny": int(ny),
            "pitch": (length / (nx - 1), width / (ny - 1)),
            "tau": tau,
            "damping_ratio": damping_ratio,
        },
    )


#: Sole kinds by name: ``builder(sole_model=...) -> PointSole``.
SOLE_BUILDERS: dict[str, Callable[..., PointSole]] = {"bed": bed_sole, "rigid": rigid_sole}


def build_sole(kind: str, sole_model=None, **options) -> PointSole:
    """Build the sole ``kind`` (a key of :data:`SOLE_BUILDERS`)."""
    try:
        builder = SOLE_BUILDERS[kind]
    except (KeyError, TypeError):
        raise ValueError(f"sole kind {kind!r} is unknown; allowed: {', '.join(sorted(SOLE_BUILDERS))}") from None
    return builder(sole_model=sole_model, **options)
