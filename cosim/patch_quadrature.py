"""Contact of a sole patch with a terrain height field, integrated over the patch.

A sole in the co-simulation touches the terrain through *patches*: rectangles of
size ``a × b`` [m] on its bottom surface (the bed sole's cells, the FFRF sole's
attachment-mode patches). A patch sampled at its centre only misses every stone
that falls between two centres; this module integrates the foam's response over
the patch's area instead, so that the patch force converges as the sampling is
refined while the number of patches (and of simulated coordinates) stays the same.

Model of one patch (centre ``c`` [m], orientation ``R``: the patch plane is spanned
by ``R[:, 0]``, ``R[:, 1]``, its outward normal is ``-R[:, 2]``; world axes, z up):

- the foam under the patch is a bed of total normal stiffness ``k`` [N/m] spread
  evenly over the patch area ``A = a b``, i.e. a pressure ``p = (k / A) d`` where
  ``d(x, y)`` is the local penetration of the terrain into the patch surface;
- ``d`` at a point ``x`` of the patch is measured normal to the terrain's local
  tangent plane, ``d = (h(x, y) - x_z) n_z`` with ``h`` the terrain height and ``n``
  its unit upward normal at ``(x, y)`` (the law of the point contacts in
  ``cosim.point_contact``; for a single sub-point it *is* that law);
- the patch force is ``F = k ∫ max(0, d) n dA / A``, acting on the patch.

Quadrature: the midpoint (tensor-product) rule on ``n_x × n_y`` equal sub-cells,
sub-point ``s`` at the centre of its sub-cell, weight ``w_s = 1 / (n_x n_y)``
(:func:`midpoint_rule`). It integrates any plane exactly (a level or tilted foot on
flat ground fully in contact gets the same force as a point at the patch centre);
its error comes from the kinks of ``max(0, d)`` at the contact boundary and from
the stones' curvature, and falls as the sub-cells shrink (measured in
``tests/test_patch_quadrature.py`` against the analytic spherical cap). The rule
also adds the patch's own second moment of area, ``σ_x² = a² (1 - 1/n_x²) / 12``
(:meth:`PatchRule.second_moments`), to the roll / pitch stiffness of a bed of
patches fully in contact: a calibration to a target stiffness must count it
(``sole_fem.calibration.calibrate_grid(patch_moments=...)``).

API:

- :func:`midpoint_rule` ``(size, n_sub) -> PatchRule`` (offsets, weights);
- :func:`subdivisions_for` ``(size, spacing)``: the smallest ``(n_x, n_y)`` whose
  sub-cells are no larger than ``spacing``;
- :meth:`PatchRule.points` ``(centres, R)``: the world sub-points of many patches;
- :func:`integrate` ``(terrain, centres, R, rule) -> PatchIntegral``: per patch the
  penetration integral ``depth = Σ w_s max(0, d_s)`` [m] (force ``k · depth``), the
  force direction ``Σ w_s max(0, d_s) n_s``, the point where the force acts, the
  contact fraction ``Σ_{d_s > 0} w_s n_z,s`` (= ∂depth/∂(downward approach), the
  patch's normal tangent stiffness over ``k``), and the per-sub-point arrays for
  other linearizations;
- :func:`sample_grid` (numba-compiled when numba is present): height and normal of a
  ``cosim.terrain.GridHeightField`` at one point, for compiled contact kernels
  (``cosim.ffrf_sole.patch_kernel`` inlines it; ``cosim.point_contact_kernel`` inlines the same
  bilinear interpolation).

Numpy (plus numba when installed); no Exudyn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sole_fem.checks import positive

__all__ = ["PatchRule", "PatchIntegral", "midpoint_rule", "subdivisions_for", "integrate", "sample_grid"]


def _positive_pair(name: str, value) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be two positive lengths (m), got {value!r}") from None
    if not (np.isfinite(a) and np.isfinite(b) and a > 0 and b > 0):
        raise ValueError(f"{name} must be two positive lengths (m), got {value!r}")
    return a, b


def _count_pair(name: str, value) -> tuple[int, int]:
    try:
        vals = tuple(value)
        ok = len(vals) == 2 and all(not isinstance(v, bool) and float(v) == int(v) and int(v) >= 1 for v in vals)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"{name} must be two integers >= 1 (sub-points along x and y), got {value!r}")
    return int(vals[0]), int(vals[1])


@dataclass(frozen=True)
class PatchRule:
    """A quadrature rule on one patch (patch-local coordinates, m).

    Attributes:
        size: (a, b) patch size along its local x and y [m].
        n_sub: (n_x, n_y) sub-points along x and y.
        offsets: (S, 2) sub-point offsets from the patch centre [m], x fastest.
        weights: (S,) weights (fractions of the patch area, sum 1).
    """

    size: tuple
    n_sub: tuple
    offsets: np.ndarray
    weights: np.ndarray

    @property
    def n_points(self) -> int:
        return int(len(self.weights))

    @property
    def spacing(self) -> tuple[float, float]:
        """Sub-cell size (a / n_x, b / n_y) [m]."""
        return self.size[0] / self.n_sub[0], self.size[1] / self.n_sub[1]

    def second_moments(self) -> tuple[float, float]:
        """(Σ w_s o_x², Σ w_s o_y²) [m²]: the rule's second moments of area about the
        patch centre per unit area, ``a² (1 - 1/n_x²) / 12`` and the same in y
        (0 for one sub-point; ``a²/12``, the exact rectangle's, as n → ∞)."""
        return (float(self.weights @ self.offsets[:, 0] ** 2), float(self.weights @ self.offsets[:, 1] ** 2))

    def points(self, centres, R) -> np.ndarray:
        """World sub-points (P, S, 3) of patches centred at ``centres`` (P, 3) [m]
        whose planes are spanned by the first two columns of ``R`` ((3, 3) for all
        patches, or (P, 3, 3) one per patch)."""
        c = np.asarray(centres, dtype=float)
        R = np.asarray(R, dtype=float)
        if c.ndim != 2 or c.shape[1] != 3:
            raise ValueError(f"centres must have shape (P, 3) in m, got {c.shape}")
        if R.shape == (3, 3):
            ex, ey = R[:, 0], R[:, 1]
            return c[:, None, :] + self.offsets[None, :, 0:1] * ex + self.offsets[None, :, 1:2] * ey
        if R.shape != (len(c), 3, 3):
            raise ValueError(f"R must have shape (3, 3) or ({len(c)}, 3, 3), got {R.shape}")
        ex, ey = R[:, None, :, 0], R[:, None, :, 1]
        return c[:, None, :] + self.offsets[None, :, 0:1] * ex + self.offsets[None, :, 1:2] * ey


def midpoint_rule(size, n_sub=(1, 1)) -> PatchRule:
    """The midpoint rule on ``n_sub = (n_x, n_y)`` equal sub-cells of a patch of
    ``size = (a, b)`` [m] (see module docstring)."""
    a, b = _positive_pair("size", size)
    nx, ny = _count_pair("n_sub", n_sub)
    ox = (np.arange(nx) + 0.5) / nx * a - a / 2
    oy = (np.arange(ny) + 0.5) / ny * b - b / 2
    X, Y = np.meshgrid(ox, oy)  # x fastest
    offsets = np.column_stack([X.ravel(), Y.ravel()])
    weights = np.full(nx * ny, 1.0 / (nx * ny))
    offsets.setflags(write=False)
    weights.setflags(write=False)
    return PatchRule((a, b), (nx, ny), offsets, weights)


def subdivisions_for(size, spacing: float) -> tuple[int, int]:
    """The smallest (n_x, n_y) whose sub-cells of a patch of ``size`` (a, b) [m] are
    at most ``spacing`` [m] on a side."""
    a, b = _positive_pair("size", size)
    s = positive("spacing", spacing, "m")
    return max(1, int(np.ceil(a / s - 1e-9))), max(1, int(np.ceil(b / s - 1e-9)))


@dataclass
class PatchIntegral:
    """Contact of P patches integrated with a :class:`PatchRule` (world axes, SI).

    Attributes:
        depth: (P,) ``Σ w_s max(0, d_s)`` [m]: the patch force is ``k · depth`` for a
            foam of normal stiffness k [N/m] under the patch.
        force_dir: (P, 3) ``Σ w_s max(0, d_s) n_s`` [m]: ``k · force_dir`` is the
            force vector (its norm is ``depth`` on flat ground).
        centre_of_pressure: (P, 3) world point where the patch force acts,
            ``Σ w_s max(0, d_s) x_s / depth`` (the patch centre where depth = 0).
        contact_fraction: (P,) ``Σ_{d_s > 0} w_s n_z,s``: ∂depth/∂(approach) for a
            downward patch motion, i.e. the patch's normal tangent stiffness is
            ``k · contact_fraction`` (1 on flat ground in full contact).
        points: (P, S, 3) sub-points (world); d: (P, S) penetrations [m] (negative:
            gap); normals: (P, S, 3) terrain normals there; weights: (S,).
    """

    depth: np.ndarray
    force_dir: np.ndarray
    centre_of_pressure: np.ndarray
    contact_fraction: np.ndarray
    points: np.ndarray
    d: np.ndarray
    normals: np.ndarray
    weights: np.ndarray


def integrate(terrain, centres, R, rule: PatchRule) -> PatchIntegral:
    """Penetration integrals of patches centred at ``centres`` (P, 3) [m] with patch
    axes ``R`` ((3, 3) or (P, 3, 3)) on ``terrain`` (a ``cosim.terrain.HeightField``,
    or anything ``cosim.terrain.as_height_field`` accepts), with ``rule``."""
    from cosim.terrain import as_height_field

    if not isinstance(rule, PatchRule):
        raise ValueError(f"rule must be a PatchRule (see midpoint_rule), got {type(rule).__name__}")
    hf = as_height_field(terrain)
    X = rule.points(centres, R)  # (P, S, 3)
    h, n = hf.height_normal(X[..., 0], X[..., 1])  # (P, S), (3, P, S)
    n = np.moveaxis(n, 0, -1)  # (P, S, 3)
    d = (h - X[..., 2]) * n[..., 2]
    dp = np.maximum(d, 0.0) * rule.weights  # (P, S)
    depth = dp.sum(axis=1)
    force_dir = np.einsum("ps,psk->pk", dp, n)
    safe = np.where(depth > 0, depth, 1.0)
    cop = np.einsum("ps,psk->pk", dp, X) / safe[:, None]
    c = np.asarray(centres, dtype=float)
    cop = np.where((depth > 0)[:, None], cop, c)
    frac = ((d > 0) * rule.weights * n[..., 2]).sum(axis=1)
    return PatchIntegral(depth, force_dir, cop, frac, X, d, n, np.asarray(rule.weights))


# ------------------------------------------------------------ compiled terrain lookup
def _sample_grid_py(grid, x0, y0, dxg, px, py):
    """Height and unit upward normal (h, n_x, n_y, n_z) of the bilinear interpolation
    of ``grid`` (nx, ny) [m] with origin (x0, y0) and spacing dxg [m] at (px, py);
    clamped to the grid's edge values outside it (``cosim.terrain.GridHeightField``)."""
    nxg = grid.shape[0]
    nyg = grid.shape[1]
    uu = (px - x0) / dxg
    vv = (py - y0) / dxg
    uu = min(max(uu, 0.0), nxg - 1.000001)
    vv = min(max(vv, 0.0), nyg - 1.000001)
    ii = int(uu)
    jj = int(vv)
    fu = uu - ii
    fv = vv - jj
    z00 = grid[ii, jj]
    z01 = grid[ii, jj + 1]
    z10 = grid[ii + 1, jj]
    z11 = grid[ii + 1, jj + 1]
    ca = z10 - z00
    cb = z01 - z00
    cc = z11 - z10 - z01 + z00
    h = z00 + ca * fu + cb * fv + cc * fu * fv
    hx = (ca + cc * fv) / dxg
    hy = (cb + cc * fu) / dxg
    inv = 1.0 / np.sqrt(1.0 + hx * hx + hy * hy)
    return h, -hx * inv, -hy * inv, inv


try:  # pragma: no cover - exercised when numba is installed (a declared dependency)
    import numba as _numba

    # inlined into the compiled callers (cosim.ffrf_sole.patch_kernel): a call per
    # sub-point cost a third of that kernel's time
    sample_grid = _numba.njit(cache=True, fastmath=False, nogil=True, inline="always")(_sample_grid_py)
except Exception:  # pragma: no cover
    sample_grid = _sample_grid_py  # type: ignore[assignment]  # numba absent: the plain function
