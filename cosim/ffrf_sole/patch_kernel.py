"""The compiled patch-area integral of the flexible sole's contact (numba, a declared
dependency): :func:`patch_integrals`, the kernel of
:meth:`cosim.ffrf_sole.patch_terrain.PatchTerrain.patch_law` (tested against its numpy
reference :meth:`~cosim.ffrf_sole.patch_terrain.PatchTerrain.reference_patch_law`).

Per step it visits up to 84 patches × 64 sub-points per sole; what keeps it cheap: the
grid's bilinear lookup (:func:`cosim.patch_quadrature.sample_grid`) is inlined into the
loop, each patch's terrain bound is read from the max-filtered grid inside the kernel
(no numpy indexing per step), and the landing prediction (the sub-points' penetration
at the step's end) is summed only for a patch that does not touch now, from the
sub-point values of the first pass (no second terrain lookup).
"""

from __future__ import annotations

import numpy as np

__all__ = ["patch_integrals"]


def _patch_integrals(x, v, R, offs, w, centre, step, mode, z0, grid, gx0, gy0, gdx, hs, ns, hmax_grid):
    """The contact of each patch integrated over its area (the midpoint rule of
    ``cosim.patch_quadrature``: sub-points at ``offs`` (np, S, 2), sole-frame x, y
    from the patch point, weights ``w`` (S,)), as one effective point law per patch.

    At sub-point s the penetration is d_s = (h − z) n_z along the terrain's local
    normal n_s; the patch's penetration integral is depth = Σ w max(0, d_s), its
    direction n̄ ∥ Σ w max(0, d_s) n_s, and its gradient −m with m = Σ_{d_s > 0}
    w n_s (d_s changes by −n_s · δx, the terrain's curvature left out): the patch
    pushes k_n depth along n̄, its stiffness k_n n̄ mᵀ, its damper d_n n̄ mᵀ (the
    rate of depth is −m · v). Returned as a point law: pe = depth / (m · n̄) along n̄
    and m (a plane under the whole patch: m = n̄ and pe its penetration). A patch not
    touching now gets the same for its sub-points predicted to touch by the step's
    end (d_s advanced by the patch point's velocity), pe shifted back to the step
    start; one touching nowhere gets its centre's point law (m = n). Terrain ``mode``: 0 flat at
    z0; 1 the grid ``grid`` (origin gx0, gy0, spacing gdx: ``cosim.terrain.
    GridHeightField``); 2 given sub-point heights ``hs`` (np, S) and normals ``ns``
    (np, S, 3). ``centre`` (np,): the index of the sub-point that stands for the
    patch point (the nearest). ``hmax_grid`` (mode 1): ``grid`` max-filtered so that
    its value at the node nearest a patch point bounds the terrain under the patch
    (``PatchTerrain``): a patch whose lowest sub-point stays above it through the step
    gets its centre's point law without visiting its sub-points.
    Returns (pe, n̄, m, inside) with inside = depth > 0."""
    npch = x.shape[0]
    S = w.shape[0]
    pe = np.empty(npch)
    nb = np.empty((npch, 3))
    mv = np.zeros((npch, 3))
    inside = np.zeros(npch, dtype=np.bool_)
    sub = np.empty((S, 4))  # a patch's sub-point penetrations and normals (first pass)
    ex0, ex1, ex2 = R[0, 0], R[1, 0], R[2, 0]
    ey0, ey1, ey2 = R[0, 1], R[1, 1], R[2, 1]
    for p in range(npch):
        if mode == 1:
            # how far below the patch point a sub-point can reach (patch tilted with the
            # frame), against the bound at the grid node nearest the patch point
            reach = 0.0
            for k in range(S):
                dz = -(ex2 * offs[p, k, 0] + ey2 * offs[p, k, 1])
                if dz > reach:
                    reach = dz
            i = min(max(int(np.rint((x[p, 0] - gx0) / gdx)), 0), grid.shape[0] - 1)
            j = min(max(int(np.rint((x[p, 1] - gy0) / gdx)), 0), grid.shape[1] - 1)
            if x[p, 2] - reach + min(v[p, 2] * step, 0.0) > hmax_grid[i, j]:
                # out of any terrain's reach this step: the point law of the sub-point
                # nearest the patch point (as below)
                kc = centre[p]
                o0, o1 = offs[p, kc, 0], offs[p, kc, 1]
                px = x[p, 0] + ex0 * o0 + ey0 * o1
                py = x[p, 1] + ex1 * o0 + ey1 * o1
                pz = x[p, 2] + ex2 * o0 + ey2 * o1
                hh, m0, m1, m2 = _sample_grid(grid, gx0, gy0, gdx, px, py)
                pe[p] = (hh - pz) * m2
                nb[p, 0], nb[p, 1], nb[p, 2] = m0, m1, m2
                mv[p, 0], mv[p, 1], mv[p, 2] = m0, m1, m2
                continue
        depth = 0.0
        fd0 = fd1 = fd2 = 0.0  # Σ w d⁺ n
        ma0 = ma1 = ma2 = 0.0  # Σ_{d > 0} w n
        hc = 0.0
        nc0, nc1, nc2 = 0.0, 0.0, 1.0
        for k in range(S):
            o0, o1 = offs[p, k, 0], offs[p, k, 1]
            px = x[p, 0] + ex0 * o0 + ey0 * o1
            py = x[p, 1] + ex1 * o0 + ey1 * o1
            pz = x[p, 2] + ex2 * o0 + ey2 * o1
            if mode == 0:
                hh, m0, m1, m2 = z0, 0.0, 0.0, 1.0
            elif mode == 1:
                hh, m0, m1, m2 = _sample_grid(grid, gx0, gy0, gdx, px, py)
            else:
                hh, m0, m1, m2 = hs[p, k], ns[p, k, 0], ns[p, k, 1], ns[p, k, 2]
            d = (hh - pz) * m2
            sub[k, 0], sub[k, 1], sub[k, 2], sub[k, 3] = d, m0, m1, m2
            if k == centre[p]:  # the sub-point nearest the patch point stands for it
                hc, nc0, nc1, nc2 = d, m0, m1, m2
            if d > 0.0:
                wd = w[k] * d
                depth += wd
                fd0 += wd * m0
                fd1 += wd * m1
                fd2 += wd * m2
                ma0 += w[k] * m0
                ma1 += w[k] * m1
                ma2 += w[k] * m2
        if depth > 0.0:
            nrm = np.sqrt(fd0 * fd0 + fd1 * fd1 + fd2 * fd2)
            n0, n1, n2 = fd0 / nrm, fd1 / nrm, fd2 / nrm
            pe[p] = depth / (ma0 * n0 + ma1 * n1 + ma2 * n2)
            mv[p, 0], mv[p, 1], mv[p, 2] = ma0, ma1, ma2
            inside[p] = True
            nb[p, 0], nb[p, 1], nb[p, 2] = n0, n1, n2
            continue
        # not touching now: the sub-points predicted to touch by the step's end
        de = 0.0
        fe0 = fe1 = fe2 = 0.0
        me0 = me1 = me2 = 0.0
        for k in range(S):
            d, m0, m1, m2 = sub[k, 0], sub[k, 1], sub[k, 2], sub[k, 3]
            d_end = d - (v[p, 0] * m0 + v[p, 1] * m1 + v[p, 2] * m2) * step
            if d_end > 0.0:
                wd = w[k] * d_end
                de += wd
                fe0 += wd * m0
                fe1 += wd * m1
                fe2 += wd * m2
                me0 += w[k] * m0
                me1 += w[k] * m1
                me2 += w[k] * m2
        if de > 0.0:
            nrm = np.sqrt(fe0 * fe0 + fe1 * fe1 + fe2 * fe2)
            n0, n1, n2 = fe0 / nrm, fe1 / nrm, fe2 / nrm
            f = me0 * n0 + me1 * n1 + me2 * n2
            pe[p] = de / f + (v[p, 0] * me0 + v[p, 1] * me1 + v[p, 2] * me2) / f * step
            mv[p, 0], mv[p, 1], mv[p, 2] = me0, me1, me2
        else:
            n0, n1, n2 = nc0, nc1, nc2
            pe[p] = hc
            mv[p, 0], mv[p, 1], mv[p, 2] = nc0, nc1, nc2
        nb[p, 0], nb[p, 1], nb[p, 2] = n0, n1, n2
    return pe, nb, mv, inside


try:
    import numba as _numba

    from cosim.patch_quadrature import sample_grid as _sample_grid

    patch_integrals = _numba.njit(cache=True)(_patch_integrals)
except Exception:  # pragma: no cover - numba is a declared dependency
    from cosim.patch_quadrature import _sample_grid_py as _sample_grid  # type: ignore[assignment]

    patch_integrals = _patch_integrals  # type: ignore[assignment]  # numba absent: the plain function
