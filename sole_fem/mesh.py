"""Meshes of the foam sole.

Sole frame (see ``sole_fem.model``): origin at the centre of the top face, x forward,
y left, z up. The foam occupies x ∈ [−L/2, L/2], y ∈ [−W/2, W/2], z ∈ [−H, 0]: the top
face z = 0 is bonded to the rigid foot, the bottom face z = −H rests on the ground.

- :func:`box_mesh`: structured hexahedra (``skfem.MeshHex``) for the rectangular sole.
- :func:`outline_mesh`: a sole outline given as a polygon (e.g. :func:`rounded_rectangle`,
  with optional polygonal cut-outs), triangulated in 2D and extruded to wedges
  (``skfem.MeshWedge1``).
- :func:`top_nodes` / :func:`bottom_nodes`: node indices of the two bonded faces.
"""
from __future__ import annotations

import math

import numpy as np
import skfem


def _check_dims(length, width, thickness) -> tuple[float, float, float]:
    out = []
    for name, v in (("length", length), ("width", width), ("thickness", thickness)):
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"sole {name} must be a positive number of metres, got {v!r}") from None
        if not math.isfinite(fv) or fv <= 0:
            raise ValueError(f"sole {name} must be a positive finite number of metres, got {v!r}")
        out.append(fv)
    return tuple(out)


def _check_count(name, n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"mesh division {name} must be an integer ≥ 1, got {n!r}")
    return int(n)


def box_mesh(length: float, width: float, thickness: float, nx: int, ny: int, nz: int) -> skfem.MeshHex:
    """Structured hex mesh of the rectangular sole, nx × ny × nz elements.

    Dimensions in metres; the top face is at z = 0 (see module docstring).
    """
    L, W, H = _check_dims(length, width, thickness)
    nx, ny, nz = (_check_count(n, v) for n, v in (("nx", nx), ("ny", ny), ("nz", nz)))
    return skfem.MeshHex.init_tensor(
        np.linspace(-L / 2, L / 2, nx + 1),
        np.linspace(-W / 2, W / 2, ny + 1),
        np.linspace(-H, 0.0, nz + 1),
    )


def thickness_of(mesh) -> float:
    """Foam thickness H of a sole mesh (top at z = 0), m."""
    return float(-mesh.p[2].min())


def top_nodes(mesh, tol: float = 1e-9) -> np.ndarray:
    """Indices of the nodes on the top face z = 0 (bonded to the rigid foot)."""
    H = thickness_of(mesh)
    return np.flatnonzero(np.abs(mesh.p[2]) <= tol * max(H, 1.0))


def bottom_nodes(mesh, tol: float = 1e-9) -> np.ndarray:
    """Indices of the nodes on the bottom face z = −H (on the ground)."""
    H = thickness_of(mesh)
    return np.flatnonzero(np.abs(mesh.p[2] + H) <= tol * max(H, 1.0))


# ----------------------------------------------------------------- outlines
def rounded_rectangle(length: float, width: float, radius: float, n_arc: int = 6) -> np.ndarray:
    """(n, 2) counter-clockwise polygon of a rectangle with rounded corners, centred at
    the origin; ``radius`` in m (0 ≤ radius ≤ min(L, W)/2), ``n_arc`` segments per corner."""
    L, W, _ = _check_dims(length, width, 1.0)
    if not (0.0 <= radius <= min(L, W) / 2):
        raise ValueError(f"corner radius must be in [0, min(L, W)/2 = {min(L, W) / 2}] m, got {radius!r}")
    n_arc = _check_count("n_arc", n_arc)
    if radius == 0.0:
        return np.array([[-L / 2, -W / 2], [L / 2, -W / 2], [L / 2, W / 2], [-L / 2, W / 2]])
    pts = []
    centres = [(L / 2 - radius, -W / 2 + radius, -np.pi / 2), (L / 2 - radius, W / 2 - radius, 0.0),
               (-L / 2 + radius, W / 2 - radius, np.pi / 2), (-L / 2 + radius, -W / 2 + radius, np.pi)]
    for cx, cy, a0 in centres:
        for a in np.linspace(a0, a0 + np.pi / 2, n_arc + 1):
            pts.append((cx + radius * np.cos(a), cy + radius * np.sin(a)))
    pts = np.array(pts)
    # drop duplicate consecutive points
    keep = np.ones(len(pts), bool)
    d = np.linalg.norm(np.diff(np.vstack([pts, pts[:1]]), axis=0), axis=1)
    keep[1:] = d[:-1] > 1e-12
    return pts[keep]


def _polygon_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _points_in_polygon(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd ray casting; pts (m, 2), poly (n, 2)."""
    x, y = pts[:, 0][:, None], pts[:, 1][:, None]
    x1, y1 = poly[:, 0][None, :], poly[:, 1][None, :]
    x2, y2 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = ((y1 > y) != (y2 > y)) & (x < (x2 - x1) * (y - y1) / (y2 - y1) + x1)
    return np.count_nonzero(cross, axis=1) % 2 == 1


def _check_polygon(name: str, poly) -> np.ndarray:
    try:
        p = np.array(poly, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an (n, 2) array of points in m") from None
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 3:
        raise ValueError(f"{name} must be an (n ≥ 3, 2) array of points, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must contain finite coordinates")
    if abs(_polygon_area(p)) < 1e-12:
        raise ValueError(f"{name} has zero area")
    if _polygon_area(p) < 0:
        p = p[::-1].copy()
    return p


def outline_mesh_2d(outline, holes=(), h: float = 0.01) -> skfem.MeshTri:
    """Triangle mesh of a polygon ``outline`` minus polygonal ``holes`` (m), target
    edge length ``h`` (m).

    Method: boundary points resampled at spacing ≤ h, interior points on a triangular
    lattice of spacing h kept at ≥ h/2 from the boundary, Delaunay triangulation
    (scipy), triangles whose centroid lies outside the region are dropped.
    Convex outlines and convex holes are handled exactly; for a non-convex outline
    the boundary edges must be shorter than the features (choose h accordingly).
    """
    from scipy.spatial import Delaunay

    outer = _check_polygon("outline", outline)
    hole_polys = [_check_polygon(f"hole {i}", hp) for i, hp in enumerate(holes)]
    try:
        h = float(h)
    except (TypeError, ValueError):
        raise ValueError(f"target edge length h must be a positive number of metres, got {h!r}") from None
    if not math.isfinite(h) or h <= 0:
        raise ValueError(f"target edge length h must be > 0 m, got {h!r}")
    ext = np.ptp(outer, axis=0)
    if h > 0.5 * ext.min():
        raise ValueError(f"target edge length h = {h} m is too coarse for an outline of size {ext} m")
    for i, hp in enumerate(hole_polys):
        if not np.all(_points_in_polygon(hp, outer)):
            raise ValueError(f"hole {i} is not inside the outline")

    def resample(poly):
        out = []
        for a, b in zip(poly, np.roll(poly, -1, axis=0)):
            n = max(1, int(math.ceil(np.linalg.norm(b - a) / h)))
            for s in np.arange(n) / n:
                out.append(a + s * (b - a))
        return np.array(out)

    boundary = [resample(outer)] + [resample(hp) for hp in hole_polys]
    bpts = np.vstack(boundary)
    lo, hi = outer.min(axis=0), outer.max(axis=0)
    dy = h * math.sqrt(3) / 2
    rows = []
    for j, yv in enumerate(np.arange(lo[1], hi[1] + dy, dy)):
        xs = np.arange(lo[0] + (h / 2 if j % 2 else 0.0), hi[0] + h, h)
        rows.append(np.column_stack([xs, np.full_like(xs, yv)]))
    lattice = np.vstack(rows)
    inside = _points_in_polygon(lattice, outer)
    for hp in hole_polys:
        inside &= ~_points_in_polygon(lattice, hp)
    lattice = lattice[inside]
    # distance from lattice points to boundary points (approx. distance to boundary)
    if len(lattice):
        d2 = ((lattice[:, None, :] - bpts[None, :, :]) ** 2).sum(-1).min(axis=1)
        lattice = lattice[d2 >= (0.5 * h) ** 2]
    pts = np.vstack([bpts, lattice])
    tri = Delaunay(pts).simplices
    cen = pts[tri].mean(axis=1)
    keep = _points_in_polygon(cen, outer)
    for hp in hole_polys:
        keep &= ~_points_in_polygon(cen, hp)
    tri = tri[keep]
    # drop slivers (zero area) that Delaunay may leave along collinear boundary points
    a = pts[tri]
    area = 0.5 * ((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1])
                  - (a[:, 2, 0] - a[:, 0, 0]) * (a[:, 1, 1] - a[:, 0, 1]))
    tri = tri[np.abs(area) > 1e-6 * h * h]
    area = area[np.abs(area) > 1e-6 * h * h]
    tri[area < 0] = tri[area < 0][:, [0, 2, 1]]
    used = np.unique(tri)
    remap = -np.ones(len(pts), int)
    remap[used] = np.arange(len(used))
    return skfem.MeshTri(pts[used].T.copy(), remap[tri].T.copy())


def outline_mesh(outline, thickness: float, holes=(), h: float = 0.01, nz: int = 4) -> skfem.MeshWedge1:
    """Wedge mesh of a sole outline (polygon, m) with polygonal cut-outs ``holes``,
    extruded from z = −thickness (bottom) to z = 0 (top) in ``nz`` layers; ``h`` the
    in-plane target edge length, m."""
    _, _, H = _check_dims(1.0, 1.0, thickness)
    nz = _check_count("nz", nz)
    m2 = outline_mesh_2d(outline, holes, h)
    n2 = m2.p.shape[1]
    zs = np.linspace(-H, 0.0, nz + 1)
    p = np.vstack([np.tile(m2.p, (1, nz + 1)), np.repeat(zs, n2)[None, :]])
    t = []
    for k in range(nz):
        lo, hi = m2.t + k * n2, m2.t + (k + 1) * n2
        t.append(np.vstack([lo, hi]))
    return skfem.MeshWedge1(p, np.hstack(t))
