"""Contact of point soles (``cosim.soles.PointSole``) with a terrain height field:
friction anchors and Maxwell branches as state, the wrench on each foot and its
tangent stiffness / damping.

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
  :meth:`PointSoleContact.evaluate` with ``update=True`` (once per integration step).

With one sub-point per patch this is the point-contact law of the first version.

:meth:`PointSoleContact.evaluate` returns per foot the wrench on the foot at the sole
frame origin (world axes) and its tangent stiffness / damping 6×6 (world axes),
vectorized over both feet (numpy; and a numba kernel, the default, that skips the
patches no terrain can reach: a max-filtered copy of the terrain grid bounds the
height under each patch).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cosim.point_contact_kernel import kernel as _kernel
from sole_fem.geometry import skew_rows

if TYPE_CHECKING:
    from cosim.soles import PointSole

__all__ = ["PointContactResult", "PointSoleContact"]


@dataclass
class PointContactResult:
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
    K: np.ndarray | None  # None unless linearized
    D: np.ndarray | None
    points: np.ndarray
    forces: np.ndarray
    active: np.ndarray
    cop: np.ndarray


class PointSoleContact:
    """The contact of ``n_feet`` identical soles with a terrain height field,
    with the per-patch friction anchors and per-sub-point Maxwell-branch forces as
    state. ``step_size``: the integration step h [s] between ``update=True`` calls
    (the Maxwell branch's update uses it)."""

    def __init__(
        self, sole: PointSole, terrain, n_feet: int = 2, compiled: bool | None = None, step_size: float = 1.0e-3
    ):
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

        self._kflat = bool(terrain.flat)
        # reach of a patch's sub-points from its centre, in the patch plane [m]
        self._reach = float(np.max(np.hypot(self.Ox, self.Oy))) if S > 1 else 0.0
        self._kgrid: np.ndarray | None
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

    def evaluate(
        self, R: np.ndarray, p: np.ndarray, v: np.ndarray, w: np.ndarray, update: bool = False, linearize: bool = True
    ) -> PointContactResult:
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
        Wx = skew_rows(w)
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
            K, D = self._tangent(rs, rt, nrm, nbar, act_s, active & ~slip, kn_s if kn_eff is None else kn_eff, dn_s)
        return PointContactResult(wrench, K, D, pn, forces, active, cop)

    def _evaluate_compiled(self, R, p, v, w, update, linearize):
        F, N = self.n_feet, self.sole.n_points
        wrench = np.empty((F, 6))
        K = np.empty((F, 6, 6))
        D = np.empty((F, 6, 6))
        pn = np.empty((F, 3, N))
        forces = np.empty((F, 3, N))
        active = np.empty((F, N), dtype=np.bool_)
        cop = np.empty((F, 3))
        _kernel(
            np.ascontiguousarray(R, dtype=float),
            np.ascontiguousarray(p, dtype=float),
            np.ascontiguousarray(v, dtype=float),
            np.ascontiguousarray(w, dtype=float),
            self.Pn,
            self.Pt,
            self.Ox,
            self.Oy,
            self.Ws,
            self.kn,
            self.kt,
            self.dn,
            self.dt,
            float(self.sole.mu),
            self.anchors,
            self.maxwell,
            self._ma,
            self._mb,
            self.branch,
            self.depth_prev,
            bool(update),
            bool(linearize),
            self._kflat,
            self._kz0,
            self._kgrid,
            self._kx0,
            self._ky0,
            self._kdx,
            self._kzmax,
            self._reach,
            wrench,
            K,
            D,
            pn,
            forces,
            active,
            cop,
        )
        if not linearize:
            K = D = None
        return PointContactResult(wrench, K, D, pn, forces, active, cop)

    def _tangent(self, rs, rt, nrm, nbar, act_s, stick, kn_s, dn_s):
        """6×6 tangent stiffness and damping per foot (see PointContactResult).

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
