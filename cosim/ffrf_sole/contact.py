"""Patch contact of a flexible sole with a terrain height field.

One contact point per bottom patch: the patch's area-weighted mean bottom point,
exactly linear in the modal coordinates and dual to the patch's attachment load (so
a stiff penalty does not lock). Normal: unilateral penalty + damping, pressure-scaled
(stiffness per patch ``k_n = c_n · E/H · A_patch``), on the patch's penetration
*integrated over its area*: the terrain is sampled at ``subsamples`` sub-points of
the patch (the midpoint rule of ``cosim.patch_quadrature``, default 8 × 8), the
patch pushes ``k_n Σ w max(0, d_s)`` along the depth-weighted terrain normal, with
stiffness ``k_n n̄ mᵀ`` (m the depth gradient; see
:func:`cosim.ffrf_sole.patch_kernel.patch_integrals`), so a stone between patch centres
is felt and the contact converges as the sampling is refined (with the same Exudyn
coordinates: ``cosim.ffrf_sole.gravel_convergence``). The force acts at the patch
point: the basis has one translation per patch, so a pressure gradient inside a
patch has no coordinate to act on (applied at the sub-points, the stiff penalty
would lock the patch against tilting). A plane under a whole patch gives the
one-point law exactly.
Tangential: an elastic–plastic "stick anchor" (bristle) law — each patch in contact
is tied to an anchor point on the ground by a tangential spring-damper, the force is
capped at μ F_n (Coulomb), and after each step the anchor is moved so that the
spring force does not exceed μ F_n (slip) and follows the patch when it is off the
ground. This holds a standing foot with zero creep (a regularized velocity-based
Coulomb law creeps at v ≈ v_ε · F_t / (μ F_n)).

How the contact enters the time step: once per step (:meth:`PatchContact.step`,
called from the sole's ``pre_step``) the anchors are updated and the patch law is
linearized at the step start: a patch is in contact if it pushes now or its normal
force predicted for the step's end is positive; it sticks (tangential spring-damper
to its anchor) unless its trial force exceeds μ F_n, then it slides with μ F_n(q)
along the frozen trial direction; the terrain is the tangent plane at the patch. The
sole's force is then ``Q0 − K (q − q0) − D (q̇ − q̇0)``, handed to Exudyn as the
stiffness, damping and force vector of a plain ``ObjectGenericODE2`` (no Python in
the Newton loop). Switching happens between steps only, as in ``cosim.point_contact``
for the point soles. (A scheme that evaluated the nonlinear law inside every Newton
iteration stalled when a walking foot unloaded — patches switching between stick,
slip and lift-off within the iteration — and was removed.)

The per-patch work of a step is one compiled kernel (:mod:`cosim.ffrf_sole.kernels`,
numba); :meth:`PatchContact.evaluate` keeps the nonlinear law in numpy, the
reference the tests hold the linearization to.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim.ffrf_sole.config import FFRFSoleConfig
from cosim.ffrf_sole.kernels import (
    DAMPING_RAMP,
    frame_blocks,
    frozen_patch_forces,
    linearize_patches,
    modal_rank_rows,
    patch_kinematics,
)
from cosim.ffrf_sole.kinematics import cross_rows
from cosim.ffrf_sole.modes import SoleModes
from cosim.ffrf_sole.patch_terrain import PatchTerrain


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


class PatchContact(PatchTerrain):
    """Penalty + stick-anchor Coulomb contact of the sole's bottom patches with a
    terrain (see the module docstring).

    Generalized coordinates of the sole: q = [p (3), e (4 Euler parameters), η (m
    modal)], the sole frame's position p (world, m) and orientation R(e), and the
    modal coordinates. A patch point is x = p + R (c + Φ̄ η). The terrain under the
    patches and the law integrated over their area are
    :class:`cosim.ffrf_sole.patch_terrain.PatchTerrain`'s.
    """

    def __init__(self, modes: SoleModes, cfg: FFRFSoleConfig, ground):
        super().__init__(modes, cfg, ground)
        EH = cfg.E / cfg.thickness
        A = modes.patch_area
        self.kn = cfg.penalty * EH * A
        self.kt = cfg.tangential_penalty * EH * A
        self.dn = cfg.contact_damping * self.kn
        self.dt = cfg.contact_damping * self.kt
        self.mu = float(cfg.friction)
        self.C = np.ascontiguousarray(modes.patch_centre)
        self.P = modes.patch_modes
        self.P2 = np.ascontiguousarray(modes.patch_modes.reshape(-1, modes.n_modes))  # (3 np, m)
        self.m = modes.n_modes
        self.anchor: np.ndarray | None = None  # (np, 3) world
        self.frozen: dict[str, Any] | None = None  # the linearized step's patch law (see step)
        self.n_steps = 0
        self._gram: np.ndarray | None = None  # running Σ k_t Φ̄_pᵀ Φ̄_p over the active patches (_modal_block)
        self._gram_active: np.ndarray | None = None

    # ---------------------------------------------------------- kinematics
    def kinematics(self, q, q_t):
        """(R, G, r, x, v): rotation, Euler-parameter map, patch points in the sole
        frame (np, 3) and in the world (np, 3), their world velocities (np, 3)."""
        return patch_kinematics(
            np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(q_t, dtype=float), self.C, self.P2
        )

    def patch_jacobian(self, R, G, r, P) -> np.ndarray:
        """B (k, 3, 7 + m): ∂x/∂[p, e, η] of the patch points with local positions r
        (k, 3) and patch modes P (k, 3, m)."""
        from cosim.ffrf_sole.kinematics import skew_rows

        B = np.zeros((len(r), 3, 7 + self.m))
        B[:, :, :3] = np.eye(3)
        B[:, :, 3:7] = -np.matmul(np.matmul(R, skew_rows(r)), G)
        B[:, :, 7:] = np.matmul(R, P)
        return B

    # ------------------------------------------------------ nonlinear law
    def evaluate(self, q, q_t) -> tuple:
        """(ContactState, R, G, r): the nonlinear patch law at (q, q_t) with the
        current anchors (normal damping faded in over the first ``DAMPING_RAMP`` of
        penetration, so that the law has no jump at touch-down)."""
        R, G, r, x, v = self.kinematics(q, q_t)
        if self.anchor is None:
            self.anchor = x.copy()
        pen, n, mv, active = self.reference_patch_law(x, R)
        vn = (v * n).sum(axis=1)
        fr = (mv * n).sum(axis=1)
        ramp = np.clip(pen / DAMPING_RAMP, 0.0, 1.0)
        # k_n depth minus the damper on the rate of depth, −m · v (ramped in)
        fn = np.where(active, self.kn * fr * pen - ramp * self.dn * (mv * v).sum(axis=1), 0.0)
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
        """Q (7 + m): the nonlinear law's generalized force on [p, e, η]."""
        st, R, G, r = self.evaluate(q, q_t)
        f_loc = st.force @ R  # rows R^T f
        Q = np.empty(7 + self.m)
        Q[:3] = st.force.sum(axis=0)
        Q[3:7] = G.T @ cross_rows(r, f_loc).sum(axis=0)
        Q[7:] = f_loc.reshape(-1) @ self.P2
        return Q

    def update_anchors(self, q, q_t) -> ContactState:
        """Move the anchors of slipping patches back to the Coulomb cone and let
        patches off the ground carry their anchor along (part of :meth:`step`).
        Returns the nonlinear law's state before the update."""
        st, R, G, r = self.evaluate(q, q_t)
        x, n = st.x, st.normal
        s = x - self.anchor
        s_t = s - np.einsum("pd,pd->p", s, n)[:, None] * n
        spring = self.kt * np.linalg.norm(s_t, axis=1)
        lim = self.mu * st.fn
        a = self.anchor
        assert a is not None  # set by the first step
        off = ~st.active
        a[off] = x[off]
        sl = st.active & (spring > lim)
        if np.any(sl):
            frac = (lim[sl] / np.maximum(spring[sl], 1e-300))[:, None]
            a[sl] = x[sl] - frac * s_t[sl]
        return st

    # ------------------------------------------------------ one time step
    def step(self, q, q_t, h: float) -> tuple:
        """Once per time step of length ``h`` (s) starting at (q, q_t): the anchor
        update (:meth:`update_anchors`) and the step's linear law (:meth:`linearize`)
        in one compiled pass. Returns (Q0, K, D)."""
        return self._linearize(q, q_t, h, True)

    def linearize(self, q, q_t, h: float) -> tuple:
        """The contact of one time step of length ``h`` (s) starting at (q, q_t) with
        the current anchors, as a force linear in the sole's coordinates: ``Q(q', q̇')
        ≈ Q0 − K (q' − q) − D (q̇' − q̇)``. Returns (Q0, K, D).

        Within the step the law is frozen: a patch is in contact if it pushes now or
        its normal force *predicted for the step's end* (penetration advanced by its
        normal velocity) is positive, so that a landing patch pushes during the step
        in which it lands; it sticks (tangential spring-damper to its anchor) unless
        its trial force exceeds μ F_n at the step start, in which case it slides with
        the force μ F_n(q') along the frozen trial direction; the terrain is its
        tangent plane at the patch. Newton then sees a smooth force, exactly linear in
        the contact: switching happens only between steps, which is what makes a
        foot that unloads converge. Full normal damping acts from touch-down (a patch
        landing undamped would bounce off the stiff penalty). The tangential tangent
        is the stick spring-damper for every patch in contact, also for those sliding
        (an elastic predictor: the cap is applied again at the next step's anchor
        update; the slide's exact tangent, zero along the plane, changes the system
        matrix whenever a patch toggles between stick and slip, and chattered at
        ±μ F_z on a stance foot). Geometric stiffness terms are dropped (O(F r) ≈
        40 N m/rad against a contact rotational stiffness of ~1e3 N m/rad). The
        dampers are the same multiple c of their springs, so D = c K.
        """
        return self._linearize(q, q_t, h, False)

    def _linearize(self, q, q_t, h: float, update_anchors: bool) -> tuple:
        R, G, r, x, v = self.kinematics(q, q_t)
        if self.anchor is None:
            self.anchor = x.copy()
        pe, n, mv, inside = self.patch_law(x, v, R, h)
        Q0, f0, Kp, Kl, nl, dl, ml, pen, act, slip, Br, KBr, KtBr = linearize_patches(
            R,
            G,
            r,
            x,
            v,
            pe,
            n,
            mv,
            inside,
            self.anchor,
            self.kn,
            self.kt,
            self.dn,
            self.dt,
            self.mu,
            float(h),
            DAMPING_RAMP,
            self.P2,
            bool(update_anchors),
        )
        # K = Σ_p B̄_pᵀ K_l,p B̄_p over the patches in contact (zero rows elsewhere)
        nq = 7 + self.m
        K = np.empty((nq, nq))
        frame_blocks(self.P2, act, Br, KBr, KtBr, K)
        K[7:, 7:] = self._modal_block(act, slip, nl, dl, ml)
        c = self.cfg.contact_damping
        self.n_steps += 1
        self.frozen = {
            "x": x,
            "v": v,
            "f": f0,
            "K": Kp,
            "D": c * Kp,
            "active": act,
            "slipping": slip,
            "normal": n,
            "gradient": mv,
            "penetration": pen,
            "start": ContactState(x, v, n, pen, f0, (f0 * n).sum(axis=1), act.copy(), slip.copy()),
        }
        return Q0, K, c * K

    def _modal_block(self, act, slip, nl, dl, ml) -> np.ndarray:
        """Σ_p Φ̄_pᵀ K_l,p Φ̄_p over the patches in contact, with K_l = k_t I +
        (k_n n mᵀ − k_t n nᵀ) + [sliding] μ k_n d mᵀ (sole frame; m the depth
        gradient, = n for a patch flat on a plane): the k_t part depends on the active
        set only and is kept as a running sum, updated by the patches that toggled
        (3 m² per patch instead of 3 k m² for all k in contact); the rank-one normal
        correction (zero on flat ground when k_n = k_t, the default) and the sliding
        part are added per step."""
        prev = self._gram_active
        if not act.any():
            self._gram = np.zeros((self.m, self.m))
        elif prev is None or np.count_nonzero(act ^ prev) > np.count_nonzero(act):
            self._gram = self._gram_of(act)
        else:
            assert self._gram is not None  # kept since the last step
            on, off = act & ~prev, prev & ~act
            if on.any():
                self._gram += self._gram_of(on)
            if off.any():
                self._gram -= self._gram_of(off)
        self._gram_active = act.copy()
        S = self._gram.copy()
        if act.any():
            U, W, V, Z = modal_rank_rows(self.P2, act, slip, nl, dl, ml, self.kn, self.kt, self.mu)
            if len(U):
                S += U.T @ W
            if len(V):
                S += V.T @ Z
        return S

    def _gram_of(self, sel) -> np.ndarray:
        """Σ_{p ∈ sel} k_t,p Φ̄_pᵀ Φ̄_p (m × m)."""
        A = (self.P[sel] * np.sqrt(self.kt[sel])[:, None, None]).reshape(-1, self.m)
        return A.T @ A

    def evaluate_frozen(self, q, q_t) -> ContactState:
        """The patch forces the linearized step applies at (q, q_t) (see
        :meth:`step`; what the sole actually receives), with the step's frozen
        normals and its linearized penetrations (pe − m · Δx / (m · n̄))."""
        fr = self.frozen
        if fr is None:
            raise ValueError("no linearized contact yet: call step() first")
        R, G, r, x, v = self.kinematics(q, q_t)
        n, m = fr["normal"], fr["gradient"]
        pen = fr["penetration"] - ((x - fr["x"]) * m).sum(axis=1) / (m * n).sum(axis=1)
        f, fn = frozen_patch_forces(
            x, v, n, fr["x"], fr["v"], fr["f"], fr["K"], float(self.cfg.contact_damping), fr["active"]
        )
        return ContactState(x, v, n, pen, f, fn, fr["active"].copy(), fr["slipping"].copy())
