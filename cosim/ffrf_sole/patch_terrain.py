"""The terrain under a flexible sole's bottom patches, and the contact integrated over
each patch's area (the base of ``cosim.ffrf_sole.contact.PatchContact``).

Each patch's penetration is integrated over its area: the terrain is sampled at
``subsamples`` sub-points of the patch (the midpoint rule of ``cosim.patch_quadrature``,
default 8 × 8, over the patch's own tributary rectangle) by one compiled call
(:func:`cosim.ffrf_sole.patch_kernel.patch_integrals`): on flat ground exactly, on a grid
height field with a bound of the terrain under each patch (the grid's maximum around
it; a patch above it is skipped), elsewhere from heights and normals sampled in numpy.
:meth:`PatchTerrain.reference_patch_law` is the same integral in numpy through
:func:`cosim.patch_quadrature.integrate`, the reference the compiled law is tested
against.
"""

from __future__ import annotations

import numpy as np

from cosim.ffrf_sole.config import FFRFSoleConfig
from cosim.ffrf_sole.modes import SoleModes
from cosim.ffrf_sole.patch_kernel import patch_integrals
from cosim.patch_quadrature import integrate, midpoint_rule

__all__ = ["PatchTerrain"]

_NO_SAMPLES = (np.zeros((1, 1)), np.zeros((1, 1, 3)))
_NO_GRID = np.zeros((2, 2))


class PatchTerrain:
    """The terrain of a sole's patches: ``ground`` (a ``cosim.terrain`` height field),
    the patch rules (``rules``, sub-point ``offsets`` (np, S, 2) in the sole frame,
    ``weights``, ``centre``: the sub-point nearest each patch point), the terrain
    height and normal under points, the patch-integrated law and its numpy reference."""

    def __init__(self, modes: SoleModes, cfg: FFRFSoleConfig, ground):
        from cosim.terrain import GridHeightField, HeightField, as_height_field
        from sole_fem.ground import Ground

        if not isinstance(ground, (Ground, HeightField)):
            raise ValueError(
                f"ground must be a sole_fem.ground.Ground or a cosim.terrain.HeightField, got {type(ground).__name__}"
            )
        ground = as_height_field(ground)  # one terrain for the law, its reference and the sensors
        self.height_field = True
        self.modes = modes
        self.cfg = cfg
        self.ground = ground
        self.flat = bool(ground.flat)
        self.z_flat = float(ground.z0) if self.flat else 0.0
        # the patch rules (cosim.patch_quadrature): sub-point offsets (np, S, 2) in the
        # sole frame from each patch point over its own tributary rectangle
        self.rules = [midpoint_rule(tuple(sz), cfg.subsamples) for sz in modes.patch_size]
        self.offsets = np.ascontiguousarray(np.stack([r.offsets for r in self.rules]))
        self.weights = np.ascontiguousarray(self.rules[0].weights)
        self.centre = np.argmin((self.offsets**2).sum(axis=2), axis=1)  # sub-point nearest each patch point
        self._terrain: tuple | None
        self._hmax_grid = _NO_GRID  # a grid's bound of the terrain under each patch (below)
        if self.flat:
            self._terrain = (0, self.z_flat, _NO_GRID, 0.0, 0.0, 1.0)
        elif isinstance(ground, GridHeightField):
            grid = ground.z
            from scipy.ndimage import maximum_filter

            self._terrain = (
                1,
                0.0,
                np.ascontiguousarray(grid, dtype=float),
                float(ground.x0),
                float(ground.y0),
                float(ground.dx),
            )
            # the grid's maximum over a square of the largest patch's half diagonal
            # (+ 2 cells) around each node: a bound of the terrain under a patch whose
            # point is nearest that node (the compiled law skips the patches above it)
            half = 0.5 * float(np.hypot(*modes.patch_size.max(axis=0)))
            cells = 2 * int(np.ceil(half / ground.dx)) + 5
            self._hmax_grid = np.ascontiguousarray(maximum_filter(grid, size=cells, mode="nearest"))
        else:  # sub-point heights and normals in numpy
            self._terrain = None

    def height_normal(self, x):
        """Terrain height (np,) and unit normal (np, 3) under the points x (np, 3)."""
        if self.flat:
            h = np.full(len(x), self.z_flat)
            n = np.zeros((len(x), 3))
            n[:, 2] = 1.0
            return h, n
        if self.height_field:
            h, n = self.ground.height_normal(x[:, 0], x[:, 1])
            return np.asarray(h), np.ascontiguousarray(np.asarray(n).T)
        h = self.ground.height(x[:, 0], x[:, 1])
        hx, hy = self.ground.gradient(x[:, 0], x[:, 1])
        n = np.column_stack([-hx, -hy, np.ones_like(hx)])
        n /= np.linalg.norm(n, axis=1)[:, None]
        return h, n

    def patch_law(self, x, v, R, step: float = 0.0) -> tuple:
        """Each patch's contact integrated over its area (compiled; see
        :func:`cosim.ffrf_sole.patch_kernel.patch_integrals`): (pe, n̄, m, inside) — the
        effective penetration along n̄ (np,), the force direction (np, 3), the depth
        gradient m (np, 3; the patch's stiffness is k_n n̄ mᵀ), touching now (np,)."""
        if self._terrain is not None:
            mode, z0, grid, x0, y0, dx = self._terrain
            hs, ns = _NO_SAMPLES
        else:
            X = self.sub_points(x, R)
            h, n = self.height_normal(X.reshape(-1, 3))
            hs = np.ascontiguousarray(h.reshape(X.shape[:2]), dtype=float)
            ns = np.ascontiguousarray(n.reshape(X.shape))
            mode, z0, grid, x0, y0, dx = 2, 0.0, _NO_GRID, 0.0, 0.0, 1.0
        return patch_integrals(
            x,
            v,
            R,
            self.offsets,
            self.weights,
            self.centre,
            float(step),
            mode,
            z0,
            grid,
            x0,
            y0,
            dx,
            hs,
            ns,
            self._hmax_grid,
        )

    def reference_patch_law(self, x, R, v=None, step: float = 0.0) -> tuple:
        """The same integral as :meth:`patch_law`, in numpy through
        :func:`cosim.patch_quadrature.integrate` (the patch rules grouped by size),
        with the landing prediction of a patch not touching now when the patch
        points' velocities ``v`` (np, 3) and the ``step`` are given: the reference
        the compiled law is tested against."""
        npch = len(x)
        pe, nb, mv, inside = np.empty(npch), np.empty((npch, 3)), np.empty((npch, 3)), np.zeros(npch, bool)
        sizes = np.round(self.modes.patch_size, 12)
        for size in np.unique(sizes, axis=0):
            sel = np.flatnonzero(np.all(sizes == size, axis=1))
            rule = self.rules[sel[0]]
            pi = integrate(self.ground, x[sel], R, rule)
            for j, p in enumerate(sel):
                d_end = pi.d[j] - (pi.normals[j] @ (np.zeros(3) if v is None else v[p])) * step
                if pi.depth[j] > 0:
                    n = pi.force_dir[j] / np.linalg.norm(pi.force_dir[j])
                    touch = pi.d[j] > 0
                    mv[p] = rule.weights[touch] @ pi.normals[j][touch]
                    pe[p], nb[p], inside[p] = pi.depth[j] / (mv[p] @ n), n, True
                elif np.any(d_end > 0):  # predicted to touch by the step's end
                    touch = d_end > 0
                    n = (rule.weights[touch] * d_end[touch]) @ pi.normals[j][touch]
                    nb[p] = n / np.linalg.norm(n)
                    mv[p] = rule.weights[touch] @ pi.normals[j][touch]
                    vm = 0.0 if v is None else v[p] @ mv[p]
                    pe[p] = (rule.weights[touch] @ d_end[touch] + vm * step) / (mv[p] @ nb[p])
                else:
                    k = self.centre[p]
                    pe[p], nb[p], mv[p] = pi.d[j, k], pi.normals[j, k], pi.normals[j, k]
        return pe, nb, mv, inside

    def sub_points(self, x, R) -> np.ndarray:
        """(np, S, 3) world sub-points of the patches at points x (np, 3), sole frame R."""
        return x[:, None, :] + self.offsets[..., 0:1] * R[:, 0] + self.offsets[..., 1:2] * R[:, 1]
