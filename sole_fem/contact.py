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
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from .geometry import skew, skew_rows
from .ground import FlatGround, Ground
from .hyperelastic import HexFE, law_for
from .material import Material
from .model import mu_of_wrench, wrench_of_mu

__all__ = ["SoleContact", "ContactResult", "ContactSolveError", "rotation", "skew"]


class ContactSolveError(RuntimeError):
    """The nonlinear contact solve failed (a numerical failure for a valid input); the
    message says what failed and what to try."""


def rotation(theta) -> np.ndarray:
    """R = exp([θ]×) (Rodrigues), θ rotation vector (rad)."""
    return np.eye(3) + rotation_minus_identity(theta)


def rotation_minus_identity(theta) -> np.ndarray:
    """R − I for R = exp([θ]×), computed without forming R (no cancellation for the
    tiny rotations of a stiff or lightly loaded sole)."""
    theta = np.asarray(theta, float)
    a = float(np.linalg.norm(theta))
    S = skew(theta)
    if a < 1e-8:
        return S + 0.5 * S @ S
    return np.sin(a) / a * S + 2.0 * (np.sin(0.5 * a) / a) ** 2 * S @ S


@dataclass
class ContactResult:
    """One static contact solve.

    Attributes:
        delta: (6,) plate pose [p, θ] (m, rad).
        wrench: (6,) wrench on the foot, at the foot's sole-frame origin, foot axes (N, N·m).
        wrench_world: (6,) same wrench in rest-frame axes (moment still at p).
        mu: (6,) [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] of ``wrench`` (NaN CoP if F_z ≤ 0).
        u: (3n,) nodal displacements, m.
        bottom: (nb,) bottom node ids; ``bottom_xy`` their rest x, y (m).
        active: (nb,) bool, nodes in contact.
        reaction: (nb, 3) ground reaction force on each bottom node, N (rest axes).
        pressure: (nb,) normal reaction / tributary area, Pa (0 off contact).
        contact_points: (nb, 3) current positions of the bottom nodes, m.
        iterations: Newton / active-set iterations; converged: bool.
    """

    delta: np.ndarray
    wrench: np.ndarray
    wrench_world: np.ndarray
    mu: np.ndarray
    u: np.ndarray
    bottom: np.ndarray
    bottom_xy: np.ndarray
    active: np.ndarray
    reaction: np.ndarray
    pressure: np.ndarray
    contact_points: np.ndarray
    iterations: int
    residual: float
    info: dict = field(default_factory=dict)
    #: (f, K, free, lu): the converged state's internal force and tangent (CSR), and the
    #: free DOFs and factorization of the last Newton step (same contact set, the
    #: previous iterate's tangent), kept so that :func:`plate_tangent` assembles and
    #: factorizes nothing again
    _state: tuple | None = field(default=None, repr=False, compare=False)

    @property
    def contact_fraction(self) -> float:
        """Fraction of bottom nodes in contact."""
        return float(np.mean(self.active))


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

    def __init__(self, mesh, material: Material | None = None, model: str | None = None,
                 ground: Ground | None = None):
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
            self.fe = _ConstrainedFE(HexFE(mesh), self.T)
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
        self.bot_dofs = (3 * self.bottom[:, None] + np.arange(3))  # (nb, 3)
        Xb = self.X[self.bottom]
        self.ground_shift = -self.H - float(np.max(self.ground.height(Xb[:, 0], Xb[:, 1])))
        if not isinstance(self.ground, FlatGround):
            # the unloaded sole touches the highest ground point under its footprint,
            # whether or not a node sits there (sampled at 0.5 mm: mesh independent)
            L, W = np.ptp(self.X[:, 0]), np.ptp(self.X[:, 1])
            gx, gy = np.meshgrid(np.linspace(-L / 2, L / 2, int(np.ceil(L / 5e-4)) + 1),
                                 np.linspace(-W / 2, W / 2, int(np.ceil(W / 5e-4)) + 1))
            self.ground_shift = min(self.ground_shift,
                                    -self.H - float(np.max(self.ground.height(gx, gy))))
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
            self._rest_cache = (f, K, free, _factorize(K[free][:, free]))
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
        nt = len(Xt)
        T = np.zeros((nt, 3, 6))
        T[:, 0, 0] = T[:, 1, 1] = T[:, 2, 2] = 1.0
        T[:, 0, 4], T[:, 0, 5] = r[:, 2], -r[:, 1]
        T[:, 1, 3], T[:, 1, 5] = -r[:, 2], r[:, 0]
        T[:, 2, 3], T[:, 2, 4] = r[:, 1], -r[:, 0]
        return T.reshape(3 * nt, 6)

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
    def solve(self, delta=None, wrench=None, mu=None, n_steps: int = 1, tol: float = 1e-11,
              max_iter: int = 60, init: ContactResult | None = None) -> ContactResult:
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
                    f"CoP ({cx:.4f}, {cy:.4f}) m is outside the footprint |x| < {L}, |y| < {W}: "
                    "no static equilibrium"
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
        what = (f"F = ({target[0]:.4g}, {target[1]:.4g}, {target[2]:.4g}) N, "
                f"tau = ({target[3]:.4g}, {target[4]:.4g}, {target[5]:.4g}) N m" if force_mode else
                f"delta = {np.array2string(target, precision=4)} (m, rad)")
        head = (f"contact solve failed for {what} on a {np.ptp(self.X[:, 0]):.4g} x "
                f"{np.ptp(self.X[:, 1]):.4g} x {self.H:.4g} m sole, E = {m.E:.4g} Pa, "
                f"nu = {m.nu:.4g} ({self.model}; {'/'.join(map(str, steps))} load steps tried): {exc}")
        if isinstance(exc, FloatingPointError) or "invert" in str(exc):
            hint = ("the load compresses the foam so far that an element would invert: use a "
                    "smaller load (mass), a stiffer foam (larger E) or a thicker sole")
        else:
            hint = "try more load steps (n_steps), a finer mesh, or a load nearer F_z0"
        return f"{head}; {hint}"

    def _initial_state(self, force_mode):
        """Rest state; on uneven ground (wrench driven) a first contact set from a
        displacement-driven vertical push, so that enough nodes touch."""
        n = self.fe.n_nodes
        u = np.zeros(3 * n)
        q = np.zeros(6)
        Xb = self.X[self.bottom]
        hb = self.ground_height(Xb[:, 0], Xb[:, 1])
        gap = Xb[:, 2] - hb  # >= 0
        active = gap <= 1e-12 + 1e-9 * self.H
        stick = np.column_stack([Xb[:, 0], Xb[:, 1], hb])
        nb = len(active)
        if force_mode and active.sum() < min(nb, max(8, nb // 10)):
            g = float(np.sort(gap)[min(nb - 1, max(8, nb // 5))])
            pre = self._solve(np.array([0, 0, -g, 0, 0, 0.0]), False, 4, 1e-6, 60)
            return pre.u.copy(), pre.delta.copy(), pre.active.copy(), stick
        return u, q, active, stick

    def _solve(self, target, force_mode, n_steps, tol, max_iter, init=None):
        fe, law = self.fe, self.law
        nb = len(self.bottom)
        u, q, active, stick = self._initial_state(force_mode and init is None)
        # ground offset of each bottom node's stick point below its rest position (0 on
        # flat ground): gaps are u_z - g0, free of the cancellation of X_z + u_z - h
        g0 = stick[:, 2] - self.X[self.bottom][:, 2]
        f_applied = float(np.linalg.norm(target[:3])) if force_mode else 0.0
        if init is not None:
            u, q, active = init.u.copy(), init.delta.copy(), init.active.copy()
        q_start = q.copy()
        it = 0
        res = np.inf
        toggles = np.zeros(nb, dtype=int)
        lu_last = free_last = None
        for step in range(1, n_steps + 1):
            s = step / n_steps
            q_goal = None if force_mode else q_start + s * (target - q_start)
            w_goal = s * target if force_mode else None
            if not force_mode:
                q = q_goal.copy()
            changed = True
            k_step = 0
            for _ in range(max_iter):
                # impose plate and contact kinematics
                ut = self._top_displacements(q)
                xt = self.X[self.top] + ut
                u[self.top_dofs] = ut.ravel()
                act = np.flatnonzero(active)
                if act.size:
                    u[self.bot_dofs[act].ravel()] = (stick[act] - self.X[self.bottom[act]]).ravel()
                at_rest = act.size == nb and not u.any() and not q.any()
                if at_rest:  # the rest state: tangent and factorization computed once
                    f, K, free, lu = self._rest()
                else:
                    f, K = fe.force_and_tangent(u, law)
                    lu = None
                fixed = np.zeros(fe.ndof, bool)
                fixed[self.top_dofs] = True
                fixed[self.bot_dofs[act].ravel()] = True
                if not at_rest:
                    free = np.flatnonzero(~fixed)
                T = self._plate_map(q)
                Q_int = -self.plate_wrench_world(f, q)  # generalized internal force on the plate
                if force_mode:
                    w_world = self.to_world_axes(w_goal, q)
                    r_q = Q_int + w_world
                else:
                    r_q = np.zeros(6)
                r_f = f[free]
                # residual relative to the reactions (or the applied force), whatever
                # the units and size of the problem
                scale = max(np.linalg.norm(f[fixed]), f_applied, 1e-300)
                res = max(np.linalg.norm(r_f), np.linalg.norm(r_q)) / scale
                if res < tol and not changed:
                    break
                if force_mode and act.size < 3:
                    raise ValueError("the sole lost contact with the ground (fewer than 3 nodes touch): "
                                     "F_z too small or the CoP outside the support")
                Kft = K[free][:, self.top_dofs] @ T  # (nf, 6)
                if lu is None:
                    lu = _factorize(K[free][:, free])
                lu_last, free_last = lu, free
                if force_mode:
                    Ktt = T.T @ (K[self.top_dofs][:, self.top_dofs] @ T)
                    if self.model == "neo_hookean":
                        # geometric terms: moment arms of the top-node forces, and the
                        # applied wrench turning with the foot (w_world = R w_foot)
                        ft = f[self.top_dofs].reshape(-1, 3)
                        r = xt - q[:3]
                        Ktt[3:, 3:] += np.einsum("aij,ajk->ik", skew_rows(ft), skew_rows(r))
                        Ktt[0:3, 3:6] -= skew(w_world[:3])
                        Ktt[3:6, 3:6] -= skew(w_world[3:])
                    Z = lu.solve(np.column_stack([r_f, Kft]))
                    S = Ktt - Kft.T @ Z[:, 1:]
                    dq = np.linalg.solve(S, -r_q + Kft.T @ Z[:, 0])
                    du_f = -(Z[:, 0] + Z[:, 1:] @ dq)
                else:
                    dq = np.zeros(6)
                    du_f = -lu.solve(r_f)
                du = np.zeros(fe.ndof)
                du[free] = du_f
                du[self.top_dofs] = T @ dq
                # backtrack if an element would invert
                alpha = 1.0
                for _ls in range(8):
                    try:
                        if self.model == "neo_hookean":
                            trial = u + alpha * du
                            if fe.min_detF(trial) <= 0.05:
                                raise FloatingPointError
                        break
                    except FloatingPointError:
                        alpha *= 0.5
                else:
                    raise FloatingPointError("Newton step inverts elements")
                u = u + alpha * du
                q = q + alpha * dq
                it += 1
                k_step += 1
                # active set update (linearized reactions / gaps after the step)
                f_pred = f + alpha * (K @ du)
                Rz = f_pred[self.bot_dofs[:, 2]]
                gap = u[self.bot_dofs[:, 2]] - g0
                rtol = 1e-10 * scale
                gtol = 1e-10 * max(float(np.abs(u).max()), 1e-15 * self.H)
                release = active & (Rz < -rtol)
                add = (~active) & (gap < -gtol)
                n_changes = int(release.sum() + add.sum())
                if k_step > 12 and n_changes > 1:
                    # safeguard against active-set cycling within a load step: only the
                    # most violated half of the changes (at least one)
                    viol = np.concatenate([np.where(release, -Rz / scale, -np.inf),
                                           np.where(add, -gap / max(float(np.abs(u).max()), 1e-300),
                                                    -np.inf)])
                    keep = np.argsort(-viol)[:max(1, n_changes // 2)]
                    sel = np.zeros(2 * nb, bool)
                    sel[keep] = True
                    release &= sel[:nb]
                    add &= sel[nb:]
                # a node that keeps toggling sits on the contact boundary (zero gap,
                # zero reaction up to the linearization error): keep it in contact
                toggles += release | add
                release &= toggles <= 4
                changed = bool(release.any() or add.any())
                active = (active & ~release) | add
                if active.sum() == 0:
                    raise ValueError("the sole lost all contact with the ground")
            else:
                raise RuntimeError(f"no convergence in {max_iter} iterations (residual {res:.3g})")
        # results (f, K: the last Newton pass's, at the converged u and q)
        w_world = self.plate_wrench_world(f, q)
        wrench = self.to_foot_axes(w_world, q)
        R = f[self.bot_dofs] * active[:, None]
        pressure = np.where(active, R[:, 2], 0.0) / self.area
        try:
            mu = mu_of_wrench(wrench)
        except ValueError:
            mu = np.concatenate([wrench[:3], [np.nan, np.nan, np.nan]])
        return ContactResult(
            delta=q.copy(), wrench=wrench, wrench_world=w_world, mu=mu, u=u, bottom=self.bottom,
            bottom_xy=self.X[self.bottom][:, :2], active=active.copy(), reaction=R, pressure=pressure,
            contact_points=self.X[self.bottom] + u[self.bot_dofs], iterations=it, residual=float(res),
            info={"n_steps": n_steps, "model": self.model,
                  "max_penetration_m": float(max(0.0, -np.min(
                      (self.X[self.bottom] + u[self.bot_dofs])[:, 2] - stick[:, 2]))),
                  "max_tension_N": float(max(0.0, -np.min(R[:, 2])))},
            _state=(f, K, free_last, lu_last),
        )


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
    if lu_prev is not None and np.array_equal(free, free_prev):
        X = _refined_solve(Kff, lu_prev, Kft)
    else:
        X = None
    if X is None:
        X = _factorize(Kff).solve(Kft)
    S = Ktt - Kft.T @ X
    if sc.model == "neo_hookean":
        ft = f[sc.top_dofs].reshape(-1, 3)
        r = sc.X[sc.top] @ rotation(q[3:]).T
        S[3:, 3:] += np.einsum("aij,ajk->ik", skew_rows(ft), skew_rows(r))
    return S


def _factorize(A):
    """Sparse LU of the (symmetric) free-DOF tangent ``A`` (SuperLU, minimum-degree
    ordering on A + Aᵀ, diagonal pivots)."""
    return spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options=dict(SymmetricMode=True))


def _refined_solve(A, lu, B, rtol: float = 1e-14, max_iter: int = 12):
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


class _ConstrainedFE:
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
