"""The terrain as the contact model sees it: a height field with normals.

The terrain shapes themselves come from ``sole_fem.ground`` (``FlatGround``,
``GravelGround(seed, ...)`` with stones of 10-20 mm, ``PlankToGravel``); this module
does not generate a second kind of gravel. It turns any of them into a
:class:`HeightField` that the per-point sole contact (``cosim.point_contact``) can query
hundreds of times per simulated second at a few microseconds per call:

- flat ground: the exact plane (height ``z``, normal ``+z``);
- any other ground: ``ground.height`` sampled once on a regular grid (default
  0.5 mm spacing over the ground's extent plus a margin), then evaluated by bilinear
  interpolation; the normal is that of the interpolated surface (its exact
  gradient within the grid cell). Outside the grid the edge values are used.
  The grid resolves the 10-20 mm stones (10-20 samples per stone radius); the
  interpolation error against ``ground.height`` is measured in the tests. Why 0.5 mm
  and not 1 mm: the interpolated surface has a kink along every grid line, and a sole
  that integrates its contact over a patch (``cosim.patch_quadrature``) on sub-points a
  few mm apart samples those kinks unevenly. On a 1 mm grid the bed sole's gravel
  contact at its default 5 x 5 sub-points missed 2 % / 1 mm of 10 x 10 on 3 of 20 stone
  beds (up to 2.37 %), and finer samplings did not get steadily closer; on a 0.5 mm grid
  it is within 1.70 % / 0.80 mm on all 20 (``python -m cosim.bed_gravel_convergence``,
  ``data/results/bed_gravel_convergence*``). The lookup costs the same; the grid takes
  four times the memory (at most 8e6 samples, 64 MB, over ``MAX_TERRAIN_AREA``).

``to_trimesh()`` gives the same surface as a triangle mesh (for plots, and for
Exudyn's own contact should one want it; the co-simulation does not use Exudyn's
``GeneralContact`` because of its per-marker cost, see ``cosim.simulation``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

DEFAULT_RESOLUTION = 0.0005  # m (see the module docstring)
DEFAULT_MARGIN = 0.05  # m, beyond the ground's extent
MAX_GRID_SAMPLES = 8_000_000  # samples of one GridHeightField (64 MB of heights)


def grid_shape(extent, resolution: float = DEFAULT_RESOLUTION, margin: float = DEFAULT_MARGIN) -> tuple[int, int]:
    """(nx, ny) samples of the grid over ``extent`` (x_min, x_max, y_min, y_max) [m]
    plus ``margin`` on every side, ``resolution`` apart."""
    xmin, xmax, ymin, ymax = extent
    nx = int(np.ceil((xmax - xmin + 2 * margin) / resolution)) + 1
    ny = int(np.ceil((ymax - ymin + 2 * margin) / resolution)) + 1
    return nx, ny


class HeightField:
    """``height_normal(x, y) -> (h, n)``: terrain height [m] and unit upward normal.

    Build with :func:`as_height_field`. ``x``, ``y``: arrays of the same shape in
    world coordinates [m]; ``h`` has that shape, ``n`` has shape ``(3,) + shape``.
    """

    flat: bool = False
    #: the ``sole_fem.ground`` object the field stands for (None: none kept)
    ground: Any = None

    def height_normal(self, x, y):  # pragma: no cover - interface
        raise NotImplementedError

    def height(self, x, y) -> np.ndarray:
        return self.height_normal(x, y)[0]


class FlatHeightField(HeightField):
    """The plane ``z = z0``."""

    flat = True

    def __init__(self, z0: float = 0.0, ground=None):
        if not np.isfinite(z0):
            raise ValueError(f"flat ground height must be finite (m), got {z0!r}")
        self.z0 = float(z0)
        self.ground = ground

    def height_normal(self, x, y):
        x = np.asarray(x, dtype=float)
        h = np.full(x.shape, self.z0)
        n = np.zeros((3,) + x.shape)
        n[2] = 1.0
        return h, n

    def to_trimesh(self, extent=(-1.0, 1.0, -1.0, 1.0)):
        from sole_fem.ground import FlatGround

        return FlatGround(z=self.z0, extent=extent).to_trimesh(
            resolution=max(extent[1] - extent[0], extent[3] - extent[2]) / 4
        )


class GridHeightField(HeightField):
    """Bilinear interpolation of ``ground.height`` sampled on a regular grid."""

    def __init__(self, ground, resolution: float = DEFAULT_RESOLUTION, margin: float = DEFAULT_MARGIN, extent=None):
        if not (np.isfinite(resolution) and resolution > 0):
            raise ValueError(f"resolution must be a positive length in m, got {resolution!r}")
        if not (np.isfinite(margin) and margin >= 0):
            raise ValueError(f"margin must be a non-negative length in m, got {margin!r}")
        ext = extent if extent is not None else ground.extent
        nx, ny = grid_shape(ext, resolution, margin)
        xmin, ymin = ext[0] - margin, ext[2] - margin
        if nx * ny > MAX_GRID_SAMPLES:
            raise ValueError(
                f"a {resolution} m grid over this terrain needs {nx * ny} samples (limit 8e6): "
                "use a coarser resolution or a smaller extent"
            )
        self.ground = ground
        self.x0, self.y0, self.dx = float(xmin), float(ymin), float(resolution)
        self.nx, self.ny = nx, ny
        xs = xmin + resolution * np.arange(nx)
        ys = ymin + resolution * np.arange(ny)
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        self.z = np.asarray(ground.height(X, Y), dtype=float).reshape(nx, ny)
        if not np.all(np.isfinite(self.z)):
            raise ValueError("the ground's height function returned non-finite values")
        self._zflat = self.z.ravel()

    @property
    def extent(self):
        return (self.x0, self.x0 + (self.nx - 1) * self.dx, self.y0, self.y0 + (self.ny - 1) * self.dx)

    def height_normal(self, x, y):
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        u = np.clip((x - self.x0) / self.dx, 0.0, self.nx - 1.000001)
        v = np.clip((y - self.y0) / self.dx, 0.0, self.ny - 1.000001)
        i = u.astype(np.intp)
        j = v.astype(np.intp)
        fu = u - i
        fv = v - j
        k = i * self.ny + j
        z = self._zflat
        z00 = z[k]
        z01 = z[k + 1]
        z10 = z[k + self.ny]
        z11 = z[k + self.ny + 1]
        a = z10 - z00
        b = z01 - z00
        c = z11 - z10 - z01 + z00
        h = z00 + a * fu + b * fv + c * fu * fv
        hx = (a + c * fv) / self.dx
        hy = (b + c * fu) / self.dx
        inv = 1.0 / np.sqrt(1.0 + hx * hx + hy * hy)
        n = np.empty((3,) + x.shape)
        n[0] = -hx * inv
        n[1] = -hy * inv
        n[2] = inv
        return h, n

    def to_trimesh(self, resolution: float = 0.002):
        return self.ground.to_trimesh(resolution=resolution)


def as_height_field(terrain="flat", resolution: float = DEFAULT_RESOLUTION) -> HeightField:
    """A :class:`HeightField` for ``terrain``: ``"flat"`` (z = 0), a
    ``sole_fem.ground`` object (``FlatGround`` becomes the exact plane), or an
    existing :class:`HeightField`."""
    if isinstance(terrain, HeightField):
        return terrain
    if isinstance(terrain, str):
        if terrain == "flat":
            return FlatHeightField(0.0)
        raise ValueError(
            f"terrain {terrain!r} is unknown; allowed: 'flat' or a "
            "sole_fem.ground object (FlatGround, GravelGround, PlankToGravel)"
        )
    from sole_fem.ground import FlatGround, Ground

    if isinstance(terrain, FlatGround):
        return FlatHeightField(terrain.z, ground=terrain)
    if isinstance(terrain, Ground) or hasattr(terrain, "height"):
        return GridHeightField(terrain, resolution=resolution)
    raise ValueError(f"terrain must be 'flat', a sole_fem.ground object or a HeightField, got {type(terrain).__name__}")
