"""The sole on the ground: top bonded to a rigid plate (the foot), bottom in
unilateral sticking contact with a ground height field.

Frames and coordinates (SI):

- Sole frame at rest: origin at the centre of the unloaded top face, x forward,
  y left, z up; the foam occupies z ∈ [−H, 0].  The ground (a
  :mod:`sole_fem.ground` height field, x-y in this frame) is shifted vertically so
  that its highest point under the bottom nodes is at z = −H: the unloaded sole
  just touches it (this is the "unloaded, resting pose" δ is measured from).
- Plate motion δ = [p, θ] (m, rad): the foot's sole frame is at p with rotation
  R(θ) = exp([θ]×) (rotation vector, world axes).  Top node X moves to
  p + R(θ) X (neo-Hookean variant) or X + p + θ × X (linear variant, small
  rotations).
- The wrench ``w = [F, τ]`` is the wrench the sole exerts on the foot, moment τ
  taken at the foot's sole-frame origin p, both **in foot (sole-frame) axes**: what
  the ankle force/torque sensor measures, moved to the sole frame.  ``mu`` is
  [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] of that wrench (``sole_fem.model.mu_of_wrench``):
  CoP in the plane z = 0 of the foot's sole frame.

Contact: a bottom node in contact sticks (high friction) at the ground point below
its rest position, (X, Y, h(X, Y)), and carries any compressive normal reaction; it
lifts off when the ground would have to pull it.  (Sticking at the rest x, y rather
than where the node touches down makes the static map δ ↔ wrench path independent;
the two differ by the lateral displacement of a node before it touches, a few µm.)
The gap of a free node is measured vertically above that same ground point.  Solved by an active set on the bottom nodes, updated after
every Newton iteration (a primal-dual active-set / semi-smooth Newton scheme); the
plate DoF are eliminated by a Schur complement (one sparse factorization of the
free-DOF tangent per iteration, 7 right-hand sides).  Driven either by δ (returns
the wrench) or by a wrench / μ (returns δ).

Modules: this one (``SoleContact``: mesh, ground, plate kinematics, the solve's
inputs and retries), ``sole_fem.contact_newton`` (the Newton / active-set solve),
``sole_fem.contact_linalg`` (factorization, hanging-node constraints,
``plate_tangent``), ``sole_fem.contact_result`` (``ContactResult``,
``ContactSolveError``); this one re-exports their public names.
"""

from __future__ import annotations

import numpy as np

from .contact_linalg import ConstrainedFE, factorize, plate_tangent
from .contact_newton import newton_solve
from .contact_result import ContactResult, ContactSolveError
from .geometry import rotation, rotation_minus_identity, skew
from .ground import FlatGround, Ground
from .hyperelastic import HexFE, law_for
from .linear import rigid_map
from .material import Material
from .model import wrench_of_mu

__all__ = [
    "SoleContact",
    "ContactResult",
    "ContactSolveError",
    "plate_tangent",
    "rotation",
    "rotation_minus_identity",
    "skew",
]


class SoleContact:
    """Sole mesh + material + ground: static solves δ → wrench and wrench → δ.

    Args:
        mesh: ``skfem.MeshHex`` of the sole (top at z = 0, bottom at z = −H; m), or a
            :class:`sole_fem.refine.ColumnMesh` (refined where the ground touches; its
            hanging nodes follow their edges, the solve runs on the other nodes).
        material: :class:`sole_fem.material.Material`.
        model: ``"linear"`` or ``"neo_hookean"`` (default ``material.model``).
        ground: a :class:`sole_fem.ground.Ground` (default flat), x-y in the sole's
            rest frame; shifted vertically so the unloaded sole just touches it.
    """

    def __init__(self, mesh, material: Material | None = None, model: str | None = None, ground: Ground | None = None):
        from .mesh import bottom_nodes, thickness_of, top_nodes

        material = material or Material()
        self.material = material
        self.law = law_for(material, model)
        self.model = self.law.name
        if ground is not None and not isinstance(ground, Ground):
            raise ValueError(f"ground must be a sole_fem.ground.Ground, got {type(ground).__name__}")
        self.ground = ground or FlatGround()
        from .refine import ColumnMesh

        self.column_mesh = mesh if isinstance(mesh, ColumnMesh) else None
        if self.column_mesh is not None:
            mesh = self.column_mesh.mesh
            self.T = self.column_mesh.constraints()
            self.node_ids = self.column_mesh.independent()
            self.fe: ConstrainedFE | HexFE = ConstrainedFE(HexFE(mesh), self.T)
        else:
            self.T = None
            self.node_ids = np.arange(mesh.p.shape[1])
            self.fe = HexFE(mesh)
        self.mesh = mesh
        self.X = mesh.p.T[self.node_ids].copy()  # (n, 3), the solved (independent) nodes
        self.H = thickness_of(mesh)
        pos = -np.ones(mesh.p.shape[1], dtype=np.int64)
        pos[self.node_ids] = np.arange(len(self.node_ids))
        self.top = pos[top_nodes(mesh)]
        self.top = self.top[self.top >= 0]
        self.bottom = pos[bottom_nodes(mesh)]
        self.bottom = self.bottom[self.bottom >= 0]
        self.top_dofs = (3 * self.top[:, None] + np.arange(3)).ravel()
        self.bot_dofs = 3 * self.bottom[:, None] + np.arange(3)  # (nb, 3)
        Xb = self.X[self.bottom]
        self.ground_shift = -self.H - float(np.max(self.ground.height(Xb[:, 0], Xb[:, 1])))
        if not isinstance(self.ground, FlatGround):
            # the unloaded sole touches the highest ground point under its footprint,
            # whether or not a node sits there (sampled at 0.5 mm: mesh independent)
            L, W = np.ptp(self.X[:, 0]), np.ptp(self.X[:, 1])
            gx, gy = np.meshgrid(
                np.linspace(-L / 2, L / 2, int(np.ceil(L / 5e-4)) + 1),
                np.linspace(-W / 2, W / 2, int(np.ceil(W / 5e-4)) + 1),
            )
            self.ground_shift = min(self.ground_shift, -self.H - float(np.max(self.ground.height(gx, gy))))
        self.area = self._tributary_areas()
        self._rest_cache = None

    # ----------------------------------------------------------------- helpers
    def ground_height(self, x, y):
        """Ground height in the sole's rest frame (m)."""
        return self.ground.height(x, y) + self.ground_shift

    def _tributary_areas(self) -> np.ndarray:
        """Bottom-node tributary areas (m²): each bottom quad face gives 1/4 of its area
        to each of its nodes (a hanging node's share goes to its edge's end nodes)."""
        conn = self.fe.conn
        Xall = self.mesh.p.T
        on_bottom = np.abs(Xall[conn, 2] + self.H) < 1e-9 * max(self.H, 1)  # (nel, 8)
        faces = np.flatnonzero(on_bottom.sum(axis=1) == 4)
        nodes = conn[faces][on_bottom[faces]].reshape(-1, 4)
        p = Xall[nodes][:, :, :2]
        a = np.ptp(p[:, :, 0], axis=1) * np.ptp(p[:, :, 1], axis=1)
        area_all = np.bincount(nodes.ravel(), weights=np.repeat(a / 4, 4), minlength=len(Xall))
        if self.T is not None:
            area_ind = self.T[0::3, 0::3].T @ area_all  # node weights of the constraints
        else:
            area_ind = area_all
        return area_ind[self.bottom]

    def _rest(self):
        """The unloaded rest state (u = 0, every bottom node on the ground, flat or
        not): internal force, tangent (= the linear-elastic stiffness), free DOFs
        (interior) and their factorization, computed once: the bonded plate stiffness
        and the first Newton step of a wrench-driven solve on flat ground share them."""
        if self._rest_cache is None:
            fe = self.fe
            f, K = fe.force_and_tangent(np.zeros(fe.ndof), self.law)
            fixed = np.zeros(fe.ndof, bool)
            fixed[self.top_dofs] = True
            fixed[self.bot_dofs.ravel()] = True
            free = np.flatnonzero(~fixed)
            self._rest_cache = (f, K, free, factorize(K[free][:, free]))
        return self._rest_cache

    def bonded_plate_stiffness(self) -> np.ndarray:
        """K6 (6×6, SI): the small-displacement plate stiffness at the top-face centre,
        bottom bonded to the ground, top to the rigid plate (the linear FEM's K6 of
        ``sole_fem.linear.condense_plate``, from the rest tangent and its
        factorization)."""
        _, K, free, lu = self._rest()
        T = self._plate_map(np.zeros(6))
        Kft = K[free][:, self.top_dofs] @ T
        K6 = T.T @ (K[self.top_dofs][:, self.top_dofs] @ T) - Kft.T @ lu.solve(Kft)
        return 0.5 * (K6 + K6.T)

    def _top_displacements(self, q):
        """(nt, 3) displacements of the top nodes under plate motion q (m)."""
        Xt = self.X[self.top]
        if self.model == "linear":
            return q[:3] + np.cross(q[3:], Xt)
        return q[:3] + Xt @ rotation_minus_identity(q[3:]).T

    def _top_positions(self, q):
        return self.X[self.top] + self._top_displacements(q)

    def _plate_map(self, q) -> np.ndarray:
        """(3 nt, 6): d(top positions)/d(t, spin)."""
        Xt = self.X[self.top]
        r = Xt if self.model == "linear" else Xt @ rotation(q[3:]).T
        return rigid_map(r.T)  # the arms r from the plate origin p

    def _frame_R(self, q):
        return rotation(q[3:])

    def plate_wrench_world(self, f, q) -> np.ndarray:
        """Wrench on the foot (rest axes, moment at p) from internal forces f."""
        ft = f[self.top_dofs].reshape(-1, 3)
        Xt = self.X[self.top]
        r = Xt if self.model == "linear" else Xt @ rotation(q[3:]).T
        return -np.concatenate([ft.sum(0), np.cross(r, ft).sum(0)])

    def to_foot_axes(self, w_world, q):
        R = self._frame_R(q)
        return np.concatenate([R.T @ w_world[:3], R.T @ w_world[3:]])

    def to_world_axes(self, w_foot, q):
        R = self._frame_R(q)
        return np.concatenate([R @ w_foot[:3], R @ w_foot[3:]])

    # ------------------------------------------------------------------ solve
    def solve(
        self,
        delta=None,
        wrench=None,
        mu=None,
        n_steps: int = 1,
        tol: float = 1e-11,
        max_iter: int = 60,
        init: ContactResult | None = None,
    ) -> ContactResult:
        """Static equilibrium.  Give exactly one of

        - ``delta`` (6,): plate pose [p, θ] (m, rad) → the wrench;
        - ``wrench`` (6,): wrench on the foot [F, τ] at the foot's sole-frame origin,
          foot axes (N, N·m), F_z > 0 → δ;
        - ``mu`` (6,): [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] → δ.

        ``n_steps``: load steps (more for large loads; retried automatically with 4
        and 16 steps if Newton fails).  ``tol``: relative residual.  ``init``: an
        earlier result of this solver to start Newton and the active set from (a
        neighbouring load in a sweep: fewer iterations; same answer, since the static
        map does not depend on the path).
        """
        given = [v is not None for v in (delta, wrench, mu)]
        if sum(given) != 1:
            raise ValueError("give exactly one of delta, wrench or mu")
        if mu is not None:
            mu = np.asarray(mu, float)
            if mu.shape != (6,) or not np.all(np.isfinite(mu)):
                raise ValueError("mu must be 6 finite numbers [Fx, Fy, Fz, x_CoP, y_CoP, Gamma_z]")
            if mu[2] <= 0:
                raise ValueError(f"F_z must be > 0 N to drive the sole by a wrench, got {mu[2]!r}")
            wrench = wrench_of_mu(mu)
        target = np.asarray(delta if delta is not None else wrench, float)
        if target.shape != (6,) or not np.all(np.isfinite(target)):
            raise ValueError("delta / wrench must be 6 finite numbers")
        force_mode = delta is None
        if force_mode and target[2] <= 0:
            raise ValueError(f"F_z must be > 0 N (the ground can only push), got {target[2]!r}")
        if force_mode:
            L = np.ptp(self.X[:, 0]) / 2
            W = np.ptp(self.X[:, 1]) / 2
            cx, cy = -target[4] / target[2], target[3] / target[2]
            if abs(cx) >= L or abs(cy) >= W:
                raise ValueError(
                    f"CoP ({cx:.4f}, {cy:.4f}) m is outside the footprint |x| < {L}, |y| < {W}: no static equilibrium"
                )
        steps = [n_steps] if n_steps > 1 else [1, 4, 16]
        last = None
        if init is not None:
            if not isinstance(init, ContactResult) or init.u.shape != (self.fe.ndof,):
                raise ValueError("init must be a ContactResult of this sole")
            try:
                return self._solve(target, force_mode, 1, tol, max_iter, init=init)
            except (RuntimeError, FloatingPointError, np.linalg.LinAlgError, ValueError) as exc:
                last = exc
        failures = []
        for ns in steps:
            try:
                return self._solve(target, force_mode, ns, tol, max_iter)
            except (RuntimeError, FloatingPointError, np.linalg.LinAlgError) as exc:
                last = exc
                failures.append(ns)
        raise ContactSolveError(self._failure_message(target, force_mode, failures, last)) from last

    def _failure_message(self, target, force_mode, steps, exc) -> str:
        """What failed, for which input, and what to try."""
        m = self.material
        what = (
            f"F = ({target[0]:.4g}, {target[1]:.4g}, {target[2]:.4g}) N, "
            f"tau = ({target[3]:.4g}, {target[4]:.4g}, {target[5]:.4g}) N m"
            if force_mode
            else f"delta = {np.array2string(target, precision=4)} (m, rad)"
        )
        head = (
            f"contact solve failed for {what} on a {np.ptp(self.X[:, 0]):.4g} x "
            f"{np.ptp(self.X[:, 1]):.4g} x {self.H:.4g} m sole, E = {m.E:.4g} Pa, "
            f"nu = {m.nu:.4g} ({self.model}; {'/'.join(map(str, steps))} load steps tried): {exc}"
        )
        if isinstance(exc, FloatingPointError) or "invert" in str(exc):
            hint = (
                "the load compresses the foam so far that an element would invert: use a "
                "smaller load (mass), a stiffer foam (larger E) or a thicker sole"
            )
        else:
            hint = "try more load steps (n_steps), a finer mesh, or a load nearer F_z0"
        return f"{head}; {hint}"

    def _solve(self, target, force_mode, n_steps, tol, max_iter, init=None) -> ContactResult:
        return newton_solve(self, target, force_mode, n_steps, tol, max_iter, init=init)
