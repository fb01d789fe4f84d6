"""Ground shapes as height functions ``z = height(x, y)`` (world frame, metres).

Three grounds share one small interface (``height``, ``normal``, ``to_trimesh``):

- :class:`FlatGround` -- the plane ``z = z0``.
- :class:`GravelGround` -- one layer of randomly packed stones (flattened
  ellipsoids, longest horizontal diameter 10-20 mm by default) half sunk in a
  flat bed, placed by seeded random sequential addition.  The surface is the
  upper envelope ``max(bed, stone tops)``.
- :class:`PlankToGravel` -- a flat wooden plank (top at ``plank_top``) for
  ``x < x_end`` followed by gravel.

Everything is vectorised numpy; ``to_trimesh`` triangulates a height map on a
regular grid (for Exudyn's contact and for plotting).  Randomness only through
the explicit ``seed``.  This module imports numpy and trimesh only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Ground", "FlatGround", "GravelGround", "PlankToGravel"]


def _check_extent(extent) -> tuple[float, float, float, float]:
    try:
        xmin, xmax, ymin, ymax = (float(v) for v in extent)
    except (TypeError, ValueError):
        raise ValueError(f"extent must be four numbers (xmin, xmax, ymin, ymax) in m, got {extent!r}") from None
    if not (np.isfinite([xmin, xmax, ymin, ymax]).all() and xmax > xmin and ymax > ymin):
        raise ValueError(
            f"extent (xmin, xmax, ymin, ymax) must be finite with xmax > xmin and ymax > ymin, got {extent!r}"
        )
    return xmin, xmax, ymin, ymax


class Ground:
    """Interface: a height field over the world x-y plane (m)."""

    extent: tuple[float, float, float, float]

    def height(self, x, y) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def gradient(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(dh/dx, dh/dy) by central differences (step 0.1 mm)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        e = 1e-4
        hx = (self.height(x + e, y) - self.height(x - e, y)) / (2 * e)
        hy = (self.height(x, y + e) - self.height(x, y - e)) / (2 * e)
        return hx, hy

    def normal(self, x, y) -> np.ndarray:
        """Unit upward surface normal, shape ``x.shape + (3,)``."""
        hx, hy = self.gradient(x, y)
        n = np.stack([-hx, -hy, np.ones_like(hx)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def to_trimesh(self, resolution: float = 0.002, extent=None):
        """Triangulated height map over ``extent`` (default: the ground's own),
        grid spacing ``resolution`` (m).  Returns a ``trimesh.Trimesh`` (open
        surface, normals up)."""
        import trimesh

        xmin, xmax, ymin, ymax = _check_extent(self.extent if extent is None else extent)
        if not (np.isfinite(resolution) and resolution > 0):
            raise ValueError(f"resolution must be a positive length in m, got {resolution!r}")
        nx = max(int(np.ceil((xmax - xmin) / resolution)), 1) + 1
        ny = max(int(np.ceil((ymax - ymin) / resolution)), 1) + 1
        if nx * ny > 4_000_000:
            raise ValueError(
                f"resolution {resolution} m over this extent needs {nx * ny} vertices "
                "(limit 4e6): use a coarser resolution or a smaller extent"
            )
        xs = np.linspace(xmin, xmax, nx)
        ys = np.linspace(ymin, ymax, ny)
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        Z = self.height(X, Y)
        verts = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
        idx = np.arange(nx * ny).reshape(nx, ny)
        a = idx[:-1, :-1].ravel()
        b = idx[1:, :-1].ravel()
        c = idx[1:, 1:].ravel()
        d = idx[:-1, 1:].ravel()
        faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
        return trimesh.Trimesh(vertices=verts, faces=faces, process=False)


@dataclass
class FlatGround(Ground):
    """The plane ``z = z`` (m); ``extent`` only matters for ``to_trimesh``."""

    z: float = 0.0
    extent: tuple = (-1.0, 1.0, -1.0, 1.0)

    def __post_init__(self):
        if not np.isfinite(self.z):
            raise ValueError(f"z must be a finite height in m, got {self.z!r}")
        self.extent = _check_extent(self.extent)

    def height(self, x, y):
        x = np.asarray(x, dtype=float)
        return np.full(np.broadcast(x, np.asarray(y)).shape, float(self.z))

    def gradient(self, x, y):
        s = np.broadcast(np.asarray(x), np.asarray(y)).shape
        return np.zeros(s), np.zeros(s)


@dataclass
class GravelGround(Ground):
    """A seeded single layer of packed stones on a flat bed.

    Parameters (SI):
      seed: integer seed of the random placement.
      extent: (xmin, xmax, ymin, ymax) of the gravel patch (m); outside it the
        ground is the bed.
      z: the height of the highest stone tops (m); every stone top lies in
        ``[z - relief, z]``.
      d_min, d_max: range of the stones' longest horizontal diameter (m),
        default 10-20 mm (a 10/20 mm gravel grading).
      packing: target fraction of the patch area covered by the stones'
        footprints (0.05 ... 0.8).
      relief: spread of the stone-top heights (m), default 4 mm.
      aspect: range of (short / long) horizontal axis ratio.
      flatness: range of (vertical / long horizontal) semi-axis ratio.

    Stones are ellipsoids with random yaw; stone ``i`` has semi-axes
    ``semi_axes[i] = (a, b, c)`` (a >= b horizontal, c vertical), centre
    ``centers[i]`` and yaw ``yaw[i]`` (rad).  The bed lies at
    ``bed_z = z - relief - 0.5 * d_min * flatness[0]`` so every stone sticks out
    of it.  Placement is random sequential addition: a stone is rejected if its
    centre is closer than ``0.8 * (r_i + r_j)`` to another one, with ``r`` the
    footprint's equivalent radius sqrt(a b) (stones may touch and slightly overlap,
    as in a packed bed; the surface is the upper envelope).
    """

    seed: int = 0
    extent: tuple = (-0.5, 0.5, -0.3, 0.3)
    z: float = 0.0
    d_min: float = 0.010
    d_max: float = 0.020
    packing: float = 0.6
    relief: float = 0.004
    aspect: tuple = (0.6, 1.0)
    flatness: tuple = (0.4, 0.7)
    centers: np.ndarray = field(init=False, repr=False)
    semi_axes: np.ndarray = field(init=False, repr=False)
    yaw: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        self.extent = _check_extent(self.extent)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        if not (np.isfinite(self.z)):
            raise ValueError(f"z must be a finite height in m, got {self.z!r}")
        if not (0 < self.d_min <= self.d_max <= 0.2):
            raise ValueError(
                f"stone diameters need 0 < d_min <= d_max <= 0.2 m, got d_min={self.d_min!r}, d_max={self.d_max!r}"
            )
        if not (0.05 <= self.packing <= 0.8):
            raise ValueError(f"packing must be in [0.05, 0.8], got {self.packing!r}")
        if not (0 <= self.relief <= 0.05):
            raise ValueError(f"relief must be in [0, 0.05] m, got {self.relief!r}")
        for name in ("aspect", "flatness"):
            lo, hi = getattr(self, name)
            if not (0 < lo <= hi <= 1):
                raise ValueError(f"{name} must be a range 0 < lo <= hi <= 1, got {(lo, hi)!r}")
        xmin, xmax, ymin, ymax = self.extent
        area = (xmax - xmin) * (ymax - ymin)
        if area / (np.pi * (self.d_min / 2) ** 2) > 2e5:
            raise ValueError("gravel extent too large for the stone size (more than ~2e5 stones)")
        self._place()

    # -- placement ---------------------------------------------------------
    def _place(self):
        rng = np.random.default_rng(int(self.seed))
        xmin, xmax, ymin, ymax = self.extent
        area = (xmax - xmin) * (ymax - ymin)
        cell = self.d_max  # >= 0.8 (r_i + r_j) for any pair
        ncx = int(np.ceil((xmax - xmin) / cell)) + 1
        ncy = int(np.ceil((ymax - ymin) / cell)) + 1
        grid: dict[tuple[int, int], list[int]] = {}
        cx, cy, req, axes, yaws = [], [], [], [], []
        covered = 0.0
        target = self.packing * area
        fails = 0
        max_fails = 3000
        while covered < target:
            a = 0.5 * rng.uniform(self.d_min, self.d_max)
            b = a * rng.uniform(*self.aspect)
            c = a * rng.uniform(*self.flatness)
            r = np.sqrt(a * b)
            x = rng.uniform(xmin, xmax)
            y = rng.uniform(ymin, ymax)
            ix = int((x - xmin) / cell)
            iy = int((y - ymin) / cell)
            ok = True
            for jx in (ix - 1, ix, ix + 1):
                for jy in (iy - 1, iy, iy + 1):
                    for k in grid.get((jx, jy), ()):
                        if (x - cx[k]) ** 2 + (y - cy[k]) ** 2 < (0.8 * (r + req[k])) ** 2:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if not ok:
                fails += 1
                if fails > max_fails:
                    raise ValueError(
                        f"could not reach packing {self.packing} (reached {covered / area:.2f}); use a lower packing"
                    )
                continue
            fails = 0
            k = len(cx)
            grid.setdefault((ix, iy), []).append(k)
            cx.append(x)
            cy.append(y)
            req.append(r)
            axes.append((a, b, c))
            yaws.append(rng.uniform(0, np.pi))
            covered += np.pi * a * b
        self.semi_axes = np.array(axes, dtype=float).reshape(-1, 3)
        tops = self.z - rng.uniform(0.0, self.relief, len(cx))
        if len(cx):
            tops[np.argmax(tops)] = self.z  # the highest top is exactly z
        self.centers = np.column_stack([cx, cy, tops - self.semi_axes[:, 2]])
        self.yaw = np.array(yaws, dtype=float)
        self.bed_z = float(self.z - self.relief - 0.5 * self.d_min * self.flatness[0])
        # bucket stones into cells for vectorised lookup
        self._cell = cell
        self._ncx, self._ncy = ncx, ncy
        counts = np.zeros(ncx * ncy, dtype=int)
        lin = []
        for (ix, iy), ks in grid.items():
            lin.append((ix * ncy + iy, ks))
            counts[ix * ncy + iy] = len(ks)
        kmax = max(int(counts.max()), 1)
        table = np.full((ncx * ncy + 1, kmax), -1, dtype=int)  # last row: empty
        for c_, ks in lin:
            table[c_, : len(ks)] = ks
        self._table = table
        cyaw, syaw = np.cos(self.yaw), np.sin(self.yaw)
        # padded stone arrays (index -1 -> a dummy stone below everything)
        self._sx = np.append(self.centers[:, 0], 0.0)
        self._sy = np.append(self.centers[:, 1], 0.0)
        self._sz = np.append(self.centers[:, 2], -np.inf)
        self._ia2 = np.append(1 / self.semi_axes[:, 0] ** 2, 1.0)
        self._ib2 = np.append(1 / self.semi_axes[:, 1] ** 2, 1.0)
        self._sc = np.append(self.semi_axes[:, 2], 0.0)
        self._cos = np.append(cyaw, 1.0)
        self._sin = np.append(syaw, 0.0)

    @property
    def diameters(self) -> np.ndarray:
        """Longest horizontal diameter of each stone (m)."""
        return 2.0 * self.semi_axes[:, 0]

    @property
    def n_stones(self) -> int:
        return int(self.semi_axes.shape[0])

    def coverage(self) -> float:
        """Sum of stone footprint areas over the patch area."""
        xmin, xmax, ymin, ymax = self.extent
        return float(np.pi * np.sum(self.semi_axes[:, 0] * self.semi_axes[:, 1]) / ((xmax - xmin) * (ymax - ymin)))

    # -- evaluation --------------------------------------------------------
    def _candidates(self, x, y):
        xmin, _, ymin, _ = self.extent
        ix = np.floor((x - xmin) / self._cell).astype(int)
        iy = np.floor((y - ymin) / self._cell).astype(int)
        empty = self._ncx * self._ncy
        cands = []
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                jx, jy = ix + dx, iy + dy
                inside = (jx >= 0) & (jx < self._ncx) & (jy >= 0) & (jy < self._ncy)
                lin = np.where(inside, jx * self._ncy + jy, empty)
                cands.append(self._table[lin])
        return np.concatenate(cands, axis=-1)  # (..., 9 kmax), -1 = none

    def height(self, x, y):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        shape = x.shape
        xf, yf = x.ravel(), y.ravel()
        out = np.full(xf.shape, self.bed_z)
        chunk = 50_000
        for s in range(0, xf.size, chunk):
            xs, ys = xf[s : s + chunk], yf[s : s + chunk]
            k = self._candidates(xs, ys)
            dx = xs[:, None] - self._sx[k]
            dy = ys[:, None] - self._sy[k]
            u = self._cos[k] * dx + self._sin[k] * dy
            v = -self._sin[k] * dx + self._cos[k] * dy
            q = 1.0 - u * u * self._ia2[k] - v * v * self._ib2[k]
            top = np.where(q > 0, self._sz[k] + self._sc[k] * np.sqrt(np.maximum(q, 0)), -np.inf)
            out[s : s + chunk] = np.maximum(out[s : s + chunk], top.max(axis=1))
        return out.reshape(shape)


@dataclass
class PlankToGravel(Ground):
    """A flat plank (top at ``plank_top``, m) covering ``x < x_end`` (m) over the
    whole width, then the gravel ``gravel`` (a :class:`GravelGround`)."""

    gravel: GravelGround = None  # type: ignore[assignment]  # None: a GravelGround(), set below
    x_end: float = 0.0
    plank_top: float = 0.0
    extent: tuple[float, float, float, float] = None  # type: ignore[assignment]  # None: the gravel's, set below

    def __post_init__(self):
        if self.gravel is None:
            self.gravel = GravelGround()
        if not isinstance(self.gravel, GravelGround):
            raise ValueError("gravel must be a GravelGround")
        if not (np.isfinite(self.x_end) and np.isfinite(self.plank_top)):
            raise ValueError("x_end and plank_top must be finite numbers in m")
        if self.plank_top < self.gravel.bed_z:
            raise ValueError(f"plank_top {self.plank_top} m lies below the gravel bed ({self.gravel.bed_z:.4f} m)")
        self.extent = _check_extent(self.gravel.extent if self.extent is None else self.extent)

    @classmethod
    def make(
        cls,
        plank_length: float,
        plank_top: float = 0.0,
        x_start: float = -0.5,
        gravel_length: float = 1.0,
        width: float = 0.6,
        seed: int = 0,
        **gravel_kw,
    ):
        """A plank of ``plank_length`` (m) from ``x_start`` followed by
        ``gravel_length`` of gravel whose highest stones are at ``plank_top``
        unless ``z`` is given."""
        if not (plank_length > 0 and gravel_length > 0 and width > 0):
            raise ValueError("plank_length, gravel_length and width must be positive (m)")
        x_end = x_start + plank_length
        gravel_kw.setdefault("z", plank_top)
        g = GravelGround(seed=seed, extent=(x_end, x_end + gravel_length, -width / 2, width / 2), **gravel_kw)
        return cls(
            gravel=g, x_end=x_end, plank_top=plank_top, extent=(x_start, x_end + gravel_length, -width / 2, width / 2)
        )

    def height(self, x, y):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return np.where(x < self.x_end, self.plank_top, self.gravel.height(x, y))
