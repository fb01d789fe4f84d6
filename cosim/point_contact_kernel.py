"""The compiled contact kernel of ``cosim.point_contact.PointSoleContact``.

The same contact law as ``PointSoleContact.evaluate`` (numpy), written as loops for
numba: one call per integration step instead of ~60 numpy calls (``tests/test_point_contact.py``
compares the two). ``kernel`` is None when numba cannot be imported.
"""

from __future__ import annotations

import numpy as np

__all__ = ["kernel"]

# The same contact law as PointSoleContact.evaluate (numpy), written as loops for numba:
# one call per integration step instead of ~60 numpy calls (tests compare the two).
# A patch whose lowest sub-point lies above the max-filtered terrain height at its
# centre (``zmax``) cannot touch: its sub-points are not evaluated.
try:  # pragma: no cover - exercised when numba is installed (a declared dependency)
    import numba as _numba

    _njit = _numba.njit(cache=True, fastmath=False, nogil=True)
except Exception:  # pragma: no cover
    _njit = None  # type: ignore[assignment]  # numba absent: no compiled kernel


def _kernel_py(
    R,
    p,
    v,
    w,
    Pn,
    Pt,
    Ox,
    Oy,
    Ws,
    kn,
    kt,
    dn,
    dt,
    mu,
    anchors,
    maxwell,
    ma,
    mb,
    sm,
    dprev,
    update,
    linearize,
    flat,
    z0,
    grid,
    x0,
    y0,
    dxg,
    zmax,
    reach,
    wrench,
    K,
    D,
    pn_out,
    forces,
    active,
    cop,
):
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


kernel = _njit(_kernel_py) if _njit is not None else None
