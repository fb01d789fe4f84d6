"""The per-step patch-contact work, compiled with numba (a declared dependency); the
terrain integral over each patch that comes before it is :mod:`cosim.ffrf_sole.patch_kernel`.

:func:`linearize_patches` does, for every patch of one sole, what
:meth:`cosim.ffrf_sole.contact.PatchContact.linearize` describes: the optional
anchor update of the stick-anchor law, the step's active set and stick/slip, the
patch force at the step start and its tangent stiffness, and the generalized force
on the sole's coordinates [p, e, η]. For the stiffness ``K = Σ_p B̄_pᵀ K_l,p B̄_p``
(B̄_p = [Rᵀ, −r̃_p G, Φ̄_p] the patch-point Jacobian in the sole frame, K_l,p the
patch stiffness in the sole frame) it returns the frame columns of B̄ and of
K_l B̄ and K_lᵀ B̄; :func:`frame_blocks` forms the frame rows and columns of K from
them (over the patches in contact only; BLAS over all 3 np rows took twice as long),
and the caller the modal block from cached patch Gram matrices plus the rank terms
of :func:`modal_rank_rows` (:class:`cosim.ffrf_sole.contact.PatchContact`).
"""

from __future__ import annotations

import numpy as np

#: Penetration over which the nonlinear law fades its normal damping in, m (the
#: reference law of ``PatchContact.evaluate`` and the anchor update).
DAMPING_RAMP = 2e-6


def _patch_kinematics(q, q_t, C, P2):
    """(R, G, r, x, v) of the patch points for sole coordinates q = [p, e, η] and
    rates q_t: rotation R(e), G_local(e), points in the sole frame r = c + Φ̄ η
    (np, 3), in the world x = p + R r, and their velocities v = ṗ + R (ω × r + Φ̄ η̇)
    with ω = G ė (sole frame)."""
    npch = C.shape[0]
    e0, e1, e2, e3 = q[3], q[4], q[5], q[6]
    R = np.empty((3, 3))
    R[0, 0] = 1 - 2 * (e2 * e2 + e3 * e3)
    R[0, 1] = 2 * (e1 * e2 - e0 * e3)
    R[0, 2] = 2 * (e1 * e3 + e0 * e2)
    R[1, 0] = 2 * (e1 * e2 + e0 * e3)
    R[1, 1] = 1 - 2 * (e1 * e1 + e3 * e3)
    R[1, 2] = 2 * (e2 * e3 - e0 * e1)
    R[2, 0] = 2 * (e1 * e3 - e0 * e2)
    R[2, 1] = 2 * (e2 * e3 + e0 * e1)
    R[2, 2] = 1 - 2 * (e1 * e1 + e2 * e2)
    G = np.empty((3, 4))
    G[0, 0], G[0, 1], G[0, 2], G[0, 3] = -2 * e1, 2 * e0, 2 * e3, -2 * e2
    G[1, 0], G[1, 1], G[1, 2], G[1, 3] = -2 * e2, -2 * e3, 2 * e0, 2 * e1
    G[2, 0], G[2, 1], G[2, 2], G[2, 3] = -2 * e3, 2 * e2, -2 * e1, 2 * e0
    w = np.zeros(3)
    for i in range(3):
        for j in range(4):
            w[i] += G[i, j] * q_t[3 + j]
    u = P2 @ q[7:]
    ut = P2 @ q_t[7:]
    r = np.empty((npch, 3))
    x = np.empty((npch, 3))
    v = np.empty((npch, 3))
    loc = np.empty(3)
    for p in range(npch):
        for i in range(3):
            r[p, i] = C[p, i] + u[3 * p + i]
        # local velocity ω × r + Φ̄ η̇
        loc[0] = w[1] * r[p, 2] - w[2] * r[p, 1] + ut[3 * p]
        loc[1] = w[2] * r[p, 0] - w[0] * r[p, 2] + ut[3 * p + 1]
        loc[2] = w[0] * r[p, 1] - w[1] * r[p, 0] + ut[3 * p + 2]
        for i in range(3):
            x[p, i] = q[i] + R[i, 0] * r[p, 0] + R[i, 1] * r[p, 1] + R[i, 2] * r[p, 2]
            v[p, i] = q_t[i] + R[i, 0] * loc[0] + R[i, 1] * loc[1] + R[i, 2] * loc[2]
    return R, G, r, x, v


def _linearize_patches(
    R, G, r, x, v, pen_in, n, mv, inside, anchor, kn, kt, dn, dt, mu, step, ramp_len, P2, update_anchors
):
    npch = x.shape[0]
    m = P2.shape[1]
    nr = 3 + G.shape[1]  # frame columns: translation + rotation parameters
    pen = np.empty(npch)
    act = np.zeros(npch, dtype=np.bool_)
    slip = np.zeros(npch, dtype=np.bool_)
    f0 = np.zeros((npch, 3))
    Kp = np.zeros((npch, 3, 3))  # world axes
    Kl = np.zeros((npch, 3, 3))  # sole frame
    nl = np.zeros((npch, 3))  # normal in the sole frame
    dl = np.zeros((npch, 3))  # sliding direction in the sole frame
    Br = np.zeros((3 * npch, nr))
    KBr = np.zeros((3 * npch, nr))
    KtBr = np.zeros((3 * npch, nr))
    Q0 = np.zeros(nr + m)
    tau = np.zeros(3)
    fl = np.zeros(3)
    rs = np.zeros((3, 3))
    ml = np.zeros((npch, 3))  # m (the depth gradient) in the sole frame
    for p in range(npch):
        n0, n1, n2 = n[p, 0], n[p, 1], n[p, 2]
        mm0, mm1, mm2 = mv[p, 0], mv[p, 1], mv[p, 2]
        fr = mm0 * n0 + mm1 * n1 + mm2 * n2  # ∂depth / ∂approach along n̄
        knp = kn[p] * fr  # the point law's stiffness and damper along n̄
        dnp = dn[p] * fr
        pp = pen_in[p]
        pen[p] = pp
        vn = v[p, 0] * n0 + v[p, 1] * n1 + v[p, 2] * n2  # for the tangent plane
        vne = (v[p, 0] * mm0 + v[p, 1] * mm1 + v[p, 2] * mm2) / fr  # −(rate of depth) / fr
        if update_anchors:
            # the nonlinear law's normal force (damping ramped in) caps the spring
            if inside[p]:
                ramp = min(max(pp / ramp_len, 0.0), 1.0)
                fnl = max(knp * pp - ramp * dnp * vne, 0.0)
                s0 = x[p, 0] - anchor[p, 0]
                s1 = x[p, 1] - anchor[p, 1]
                s2 = x[p, 2] - anchor[p, 2]
                sn = s0 * n0 + s1 * n1 + s2 * n2
                t0, t1, t2 = s0 - sn * n0, s1 - sn * n1, s2 - sn * n2
                spring = kt[p] * np.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
                lim = mu * fnl
                if spring > lim:
                    frac = lim / max(spring, 1e-300)
                    anchor[p, 0] = x[p, 0] - frac * t0
                    anchor[p, 1] = x[p, 1] - frac * t1
                    anchor[p, 2] = x[p, 2] - frac * t2
            else:
                anchor[p, 0] = x[p, 0]
                anchor[p, 1] = x[p, 1]
                anchor[p, 2] = x[p, 2]
        fn0 = knp * pp - dnp * vne
        pen_end = pp - vne * step
        a = (inside[p] and fn0 > 0.0) or (pen_end > 0.0 and knp * pen_end - dnp * vne > 0.0)
        if not a:
            continue
        act[p] = True
        s0 = x[p, 0] - anchor[p, 0]
        s1 = x[p, 1] - anchor[p, 1]
        s2 = x[p, 2] - anchor[p, 2]
        sn = s0 * n0 + s1 * n1 + s2 * n2
        w0 = v[p, 0] - vn * n0
        w1 = v[p, 1] - vn * n1
        w2 = v[p, 2] - vn * n2
        tr0 = -(kt[p] * (s0 - sn * n0) + dt[p] * w0)
        tr1 = -(kt[p] * (s1 - sn * n1) + dt[p] * w1)
        tr2 = -(kt[p] * (s2 - sn * n2) + dt[p] * w2)
        mag = np.sqrt(tr0 * tr0 + tr1 * tr1 + tr2 * tr2)
        sl = mag > mu * max(fn0, 0.0)
        slip[p] = sl
        inv = 1.0 / max(mag, 1e-300)
        d0, d1, d2 = tr0 * inv, tr1 * inv, tr2 * inv
        if sl:
            f0[p, 0] = fn0 * n0 + mu * fn0 * d0
            f0[p, 1] = fn0 * n1 + mu * fn0 * d1
            f0[p, 2] = fn0 * n2 + mu * fn0 * d2
        else:
            f0[p, 0] = fn0 * n0 + tr0
            f0[p, 1] = fn0 * n1 + tr1
            f0[p, 2] = fn0 * n2 + tr2
        nv = (n0, n1, n2)
        dv = (d0, d1, d2)
        mw = (mm0, mm1, mm2)
        for i in range(3):
            for j in range(3):
                k = kn[p] * nv[i] * mw[j] + kt[p] * ((1.0 if i == j else 0.0) - nv[i] * nv[j])
                if sl:
                    k += mu * kn[p] * dv[i] * mw[j]
                Kp[p, i, j] = k
        # sole-frame normal, depth gradient, sliding direction and K_l = Rᵀ K_p R
        for i in range(3):
            nl[p, i] = R[0, i] * n0 + R[1, i] * n1 + R[2, i] * n2
            dl[p, i] = R[0, i] * d0 + R[1, i] * d1 + R[2, i] * d2
            ml[p, i] = R[0, i] * mm0 + R[1, i] * mm1 + R[2, i] * mm2
        for i in range(3):
            for j in range(3):
                k = kn[p] * nl[p, i] * ml[p, j] + kt[p] * ((1.0 if i == j else 0.0) - nl[p, i] * nl[p, j])
                if sl:
                    k += mu * kn[p] * dl[p, i] * ml[p, j]
                Kl[p, i, j] = k
        # generalized force: Σ B̄_pᵀ Rᵀ f_p
        fx, fy, fz = f0[p, 0], f0[p, 1], f0[p, 2]
        Q0[0] += fx
        Q0[1] += fy
        Q0[2] += fz
        for i in range(3):
            fl[i] = R[0, i] * fx + R[1, i] * fy + R[2, i] * fz
        r0, r1, r2 = r[p, 0], r[p, 1], r[p, 2]
        tau[0] += r1 * fl[2] - r2 * fl[1]
        tau[1] += r2 * fl[0] - r0 * fl[2]
        tau[2] += r0 * fl[1] - r1 * fl[0]
        for i in range(3):
            row = 3 * p + i
            for j in range(m):
                Q0[nr + j] += P2[row, j] * fl[i]
        # frame columns of B̄_p = [Rᵀ, −r̃ G] and of K_l B̄_p, K_lᵀ B̄_p
        rs[0, 1], rs[0, 2] = -r2, r1
        rs[1, 0], rs[1, 2] = r2, -r0
        rs[2, 0], rs[2, 1] = -r1, r0
        for i in range(3):
            bi = 3 * p + i
            for j in range(3):
                Br[bi, j] = R[j, i]
            for j in range(nr - 3):
                s = 0.0
                for l in range(3):
                    s -= rs[i, l] * G[l, j]
                Br[bi, 3 + j] = s
        for i in range(3):
            for j in range(nr):
                a0 = 0.0
                a1 = 0.0
                for l in range(3):
                    a0 += Kl[p, i, l] * Br[3 * p + l, j]
                    a1 += Kl[p, l, i] * Br[3 * p + l, j]
                KBr[3 * p + i, j] = a0
                KtBr[3 * p + i, j] = a1
    for j in range(nr - 3):
        Q0[3 + j] = G[0, j] * tau[0] + G[1, j] * tau[1] + G[2, j] * tau[2]
    return Q0, f0, Kp, Kl, nl, dl, ml, pen, act, slip, Br, KBr, KtBr


def _frame_blocks(P2, act, Br, KBr, KtBr, K):
    """The frame rows and columns of K = Σ_p B̄_pᵀ K_l,p B̄_p, written into K (nq, nq)
    from the frame columns of :func:`linearize_patches` (rows of the patches not in
    contact are zero and skipped): K[:nr, :nr] = B̄_rᵀ K_l B̄_r, K[nr:, :nr] = Φ̄ᵀ K_l B̄_r,
    K[:nr, nr:] = (Φ̄ᵀ K_lᵀ B̄_r)ᵀ, with Φ̄ = P2 (3 np, m) and nr frame coordinates."""
    nr = Br.shape[1]
    m = P2.shape[1]
    ff = np.zeros((nr, nr))
    mf = np.zeros((nr, m))  # (Φ̄ᵀ K_l B̄_r)ᵀ
    fm = np.zeros((nr, m))  # (Φ̄ᵀ K_lᵀ B̄_r)ᵀ
    for p in range(act.shape[0]):
        if not act[p]:
            continue
        for row in range(3 * p, 3 * p + 3):
            for c in range(nr):
                a = KBr[row, c]
                b = KtBr[row, c]
                for d in range(nr):
                    ff[d, c] += Br[row, d] * a
                for j in range(m):
                    mf[c, j] += a * P2[row, j]
                    fm[c, j] += b * P2[row, j]
    for c in range(nr):
        for d in range(nr):
            K[c, d] = ff[c, d]
        for j in range(m):
            K[nr + j, c] = mf[c, j]
            K[c, nr + j] = fm[c, j]


def _modal_rank_rows(P2, act, slip, nl, dl, ml, kn, kt, mu):
    """The modal block's per-step part beyond the k_t Gram sum (see
    ``PatchContact._modal_block``) as rows: Σ_p Φ̄_pᵀ (K_l,p − k_t,p I) Φ̄_p =
    Uᵀ W + Vᵀ Z over the patches in contact, with K_l,p − k_t I = n (k_n m − k_t n)ᵀ
    (+ μ k_n d mᵀ sliding; sole frame: n the normal, m the depth gradient, d the
    sliding direction). Row of U, W: Φ̄_pᵀ n and Φ̄_pᵀ (k_n m − k_t n), for the
    patches where the normal correction does not vanish (> 1e-12 k_t; zero on flat
    ground fully in contact when k_n = k_t); of V, Z: μ k_n Φ̄_pᵀ d and Φ̄_pᵀ m for
    the sliding ones. Returns (U, W, V, Z), each (rows, m)."""
    npch = act.shape[0]
    m = P2.shape[1]
    corr = np.empty((npch, 3))
    row = np.zeros(npch, dtype=np.bool_)  # the normal correction does not vanish
    nu = 0
    nv = 0
    for p in range(npch):
        if not act[p]:
            continue
        big = 0.0
        for i in range(3):
            corr[p, i] = kn[p] * ml[p, i] - kt[p] * nl[p, i]
            big = max(big, abs(corr[p, i]))
        if big > 1e-12 * kt[p]:
            row[p] = True
            nu += 1
        if slip[p]:
            nv += 1
    U = np.empty((nu, m))
    W = np.empty((nu, m))
    V = np.empty((nv, m))
    Z = np.empty((nv, m))
    a = 0
    b = 0
    for p in range(npch):
        if not act[p]:
            continue
        r0, r1, r2 = 3 * p, 3 * p + 1, 3 * p + 2
        if row[p]:
            for j in range(m):
                U[a, j] = P2[r0, j] * nl[p, 0] + P2[r1, j] * nl[p, 1] + P2[r2, j] * nl[p, 2]
                W[a, j] = P2[r0, j] * corr[p, 0] + P2[r1, j] * corr[p, 1] + P2[r2, j] * corr[p, 2]
            a += 1
        if slip[p]:
            s = mu * kn[p]
            for j in range(m):
                V[b, j] = (P2[r0, j] * dl[p, 0] + P2[r1, j] * dl[p, 1] + P2[r2, j] * dl[p, 2]) * s
                Z[b, j] = P2[r0, j] * ml[p, 0] + P2[r1, j] * ml[p, 1] + P2[r2, j] * ml[p, 2]
            b += 1
    return U, W, V, Z


def _frozen_patch_forces(x, v, n, x0, v0, f0, K, c, act):
    """The linearized step's patch forces at (x, v): f = f0 − K (x − x0) − c K (v − v0)
    on the active patches (0 elsewhere) and their parts along the normals n."""
    npch = x.shape[0]
    f = np.zeros((npch, 3))
    fn = np.zeros(npch)
    for p in range(npch):
        if not act[p]:
            continue
        for i in range(3):
            s = f0[p, i]
            for j in range(3):
                s -= K[p, i, j] * ((x[p, j] - x0[p, j]) + c * (v[p, j] - v0[p, j]))
            f[p, i] = s
        fn[p] = f[p, 0] * n[p, 0] + f[p, 1] * n[p, 1] + f[p, 2] * n[p, 2]
    return f, fn


def _resultant(x, f, fn, act, point):
    """Wrench [Σ f, Σ (x − point) × f] (6,) and centre of pressure (3,) of the patch
    forces (normal-force weighted over the active patches; NaN when none pushes)."""
    w = np.zeros(6)
    cop = np.zeros(3)
    total = 0.0
    for p in range(x.shape[0]):
        d0, d1, d2 = x[p, 0] - point[0], x[p, 1] - point[1], x[p, 2] - point[2]
        f0_, f1_, f2_ = f[p, 0], f[p, 1], f[p, 2]
        w[0] += f0_
        w[1] += f1_
        w[2] += f2_
        w[3] += d1 * f2_ - d2 * f1_
        w[4] += d2 * f0_ - d0 * f2_
        w[5] += d0 * f1_ - d1 * f0_
        if act[p]:
            total += fn[p]
            for i in range(3):
                cop[i] += fn[p] * x[p, i]
    if total > 0.0:
        cop /= total
    else:
        cop[:] = np.nan
    return w, cop


try:
    import numba as _numba

    linearize_patches = _numba.njit(cache=True)(_linearize_patches)
    patch_kinematics = _numba.njit(cache=True)(_patch_kinematics)
    frozen_patch_forces = _numba.njit(cache=True)(_frozen_patch_forces)
    modal_rank_rows = _numba.njit(cache=True)(_modal_rank_rows)
    frame_blocks = _numba.njit(cache=True)(_frame_blocks)
    resultant = _numba.njit(cache=True)(_resultant)
except Exception:  # pragma: no cover - numba is a declared dependency
    linearize_patches = _linearize_patches  # type: ignore[assignment]  # numba absent: the plain functions
    patch_kinematics = _patch_kinematics  # type: ignore[assignment]
    frozen_patch_forces = _frozen_patch_forces  # type: ignore[assignment]
    modal_rank_rows = _modal_rank_rows  # type: ignore[assignment]
    frame_blocks = _frame_blocks  # type: ignore[assignment]
    resultant = _resultant  # type: ignore[assignment]
