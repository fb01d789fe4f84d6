"""Meshes of the foam sole.

Sole frame (see ``sole_fem.model``): origin at the centre of the top face, x forward,
y left, z up. The foam occupies x ∈ [−L/2, L/2], y ∈ [−W/2, W/2], z ∈ [−H, 0]: the top
face z = 0 is bonded to the rigid foot, the bottom face z = −H rests on the ground.

- :func:`box_mesh`: structured hexahedra (``skfem.MeshHex``) for the rectangular sole.
- :func:`outline_mesh`: a sole outline given as a polygon (e.g. :func:`rounded_rectangle`,
  with optional polygonal cut-outs) or as a ``sole_fem.outline.Outline`` read from CAD,
  meshed in 2-D by Triangle (:func:`outline_mesh_2d`; any simple polygon with holes) and
  extruded to wedges (``skfem.MeshWedge1``) or hexahedra (``skfem.MeshHex``).
- :func:`top_nodes` / :func:`bottom_nodes`: node indices of the two bonded faces.
"""

from __future__ import annotations

import math

import numpy as np
import skfem

from .checks import positive


def _check_dims(length, width, thickness) -> tuple[float, float, float]:
    return (
        positive("sole length", length, "metres"),
        positive("sole width", width, "metres"),
        positive("sole thickness", thickness, "metres"),
    )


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
    centres = [
        (L / 2 - radius, -W / 2 + radius, -np.pi / 2),
        (L / 2 - radius, W / 2 - radius, 0.0),
        (-L / 2 + radius, W / 2 - radius, np.pi / 2),
        (-L / 2 + radius, -W / 2 + radius, np.pi),
    ]
    for cx, cy, a0 in centres:
        for a in np.linspace(a0, a0 + np.pi / 2, n_arc + 1):
            pts.append((cx + radius * np.cos(a), cy + radius * np.sin(a)))
    arr = np.array(pts)
    # drop duplicate consecutive points
    keep = np.ones(len(arr), bool)
    d = np.linalg.norm(np.diff(np.vstack([arr, arr[:1]]), axis=0), axis=1)
    keep[1:] = d[:-1] > 1e-12
    return arr[keep]


def _rings_of(outline, holes):
    """The checked outline (``sole_fem.outline.Outline``) of a polygon and its holes (m)."""
    from .outline import Outline

    if isinstance(outline, Outline):
        if len(holes):
            raise ValueError("give holes either in the Outline or as holes=, not both")
        return outline
    rings = []
    for name, poly in [("outline", outline)] + [(f"hole {i}", hp) for i, hp in enumerate(holes)]:
        try:
            p = np.array(poly, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be an (n, 2) array of points in m") from None
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 3:
            raise ValueError(f"{name} must be an (n ≥ 3, 2) array of points, got shape {p.shape}")
        rings.append(p)
    return Outline.from_rings(rings, where="outline", shell_index=0)


#: Maximum triangle area in units of (edge length)²: with Triangle's quality
#: refinement (minimum angle 30°) this gives a mean edge close to the target (measured).
_AREA_PER_EDGE2 = 0.65


def _triangulate(sole, edge: float):
    """Constrained quality Delaunay triangulation (Shewchuk's Triangle, via the
    ``triangle`` package) of the outline minus its holes; target edge ``edge`` (m).
    Returns (points (n, 2), triangles (m, 3) counter-clockwise)."""
    import triangle
    from shapely.geometry import Polygon

    verts: list[np.ndarray] = []
    segs: list[tuple[int, int]] = []
    for ring in (sole.shell, *sole.holes):
        pts = []
        for a, b in zip(ring, np.roll(ring, -1, axis=0)):
            n = max(1, int(math.ceil(np.linalg.norm(b - a) / edge - 1e-9)))
            pts.extend(a + (b - a) * (np.arange(n)[:, None] / n))
        i0, m = len(verts), len(pts)
        verts.extend(pts)
        segs.extend((i0 + k, i0 + (k + 1) % m) for k in range(m))
    data = {"vertices": np.array(verts), "segments": np.array(segs, dtype=np.int32)}
    if sole.holes:
        data["holes"] = np.array([Polygon(h).representative_point().coords[0] for h in sole.holes])
    # p: planar straight-line graph, q30: minimum angle 30°, a: maximum area (fixed-point
    # notation: Triangle's switch parser does not read exponents), Q: quiet
    area = format(_AREA_PER_EDGE2 * edge * edge, ".20f")
    out = triangle.triangulate(data, f"pq30a{area}Q")
    p, t = np.asarray(out["vertices"], float), np.asarray(out["triangles"], np.int64)
    a = p[t]
    signed = (a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1]) - (a[:, 2, 0] - a[:, 0, 0]) * (
        a[:, 1, 1] - a[:, 0, 1]
    )
    t[signed < 0] = t[signed < 0][:, [0, 2, 1]]
    used = np.unique(t)
    remap = -np.ones(len(p), np.int64)
    remap[used] = np.arange(len(used))
    return p[used], remap[t]


def _check_h(sole, h) -> float:
    h = positive("target edge length h", h, "metres")
    ext = np.ptp(sole.shell, axis=0)
    if h > 0.5 * ext.min():
        raise ValueError(f"target edge length h = {h} m is too coarse for an outline of size {ext} m")
    return h


def outline_mesh_2d(outline, holes=(), h: float = 0.01, cells: str = "tri"):
    """2-D mesh of a polygon ``outline`` minus polygonal ``holes`` (m), or of a
    ``sole_fem.outline.Outline``; target edge length ``h`` (m).

    ``cells="tri"``: a quality constrained Delaunay triangulation (Triangle; minimum
    angle 30°, maximum area 0.65 h²) → ``skfem.MeshTri``. ``cells="quad"``: the same
    triangulation at edge 2h with every triangle split into three quadrilaterals
    (vertex, two edge midpoints, centroid) → ``skfem.MeshQuad``, all convex, edges ≈ h.
    Any simple polygon with holes is meshed exactly (the boundary vertices are mesh
    nodes; non-convex outlines included); the input is checked as in
    :meth:`sole_fem.outline.Outline.from_rings`.
    """
    if cells not in ("tri", "quad"):
        raise ValueError(f"cells must be 'tri' or 'quad', got {cells!r}")
    sole = _rings_of(outline, holes)
    h = _check_h(sole, h)
    if cells == "tri":
        p, t = _triangulate(sole, h)
        return skfem.MeshTri(p.T.copy(), t.T.copy())
    p, t = _triangulate(sole, 2.0 * h)
    P, Q = _split_triangles(p, t)
    return skfem.MeshQuad(P.T.copy(), Q.T.copy())


def _split_triangles(p: np.ndarray, t: np.ndarray):
    """Each counter-clockwise triangle (a, b, c) → quads (a, m_ab, g, m_ca),
    (b, m_bc, g, m_ab), (c, m_ca, g, m_bc), g the centroid (counter-clockwise)."""
    nt = len(t)
    edges = np.sort(np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    uniq, inv = np.unique(edges, axis=0, return_inverse=True)
    inv = inv.reshape(3, nt).T  # ids of edges ab, bc, ca
    n0 = len(p)
    P = np.vstack([p, p[uniq].mean(axis=1), p[t].mean(axis=1)])
    m = n0 + inv
    g = n0 + len(uniq) + np.arange(nt)
    Q = np.vstack(
        [
            np.column_stack([t[:, 0], m[:, 0], g, m[:, 2]]),
            np.column_stack([t[:, 1], m[:, 1], g, m[:, 0]]),
            np.column_stack([t[:, 2], m[:, 2], g, m[:, 1]]),
        ]
    )
    return P, Q


def outline_mesh(outline, thickness: float, holes=(), h: float = 0.01, nz: int = 4, cells: str = "wedge"):
    """3-D mesh of a sole outline (polygon, m, or ``sole_fem.outline.Outline``) with
    polygonal cut-outs ``holes``, extruded from z = −thickness (bottom) to z = 0 (top) in
    ``nz`` layers; ``h`` the in-plane target edge length, m.

    ``cells="wedge"``: triangles → prisms (``skfem.MeshWedge1``; linear FEM only);
    ``cells="hex"``: quadrilaterals → hexahedra (``skfem.MeshHex``), the element the
    nonlinear contact FEM (``sole_fem.contact``) needs as well.
    """
    if cells not in ("wedge", "hex"):
        raise ValueError(f"cells must be 'wedge' or 'hex', got {cells!r}")
    _, _, H = _check_dims(1.0, 1.0, thickness)
    nz = _check_count("nz", nz)
    m2 = outline_mesh_2d(outline, holes, h, cells="tri" if cells == "wedge" else "quad")
    n2 = m2.p.shape[1]
    zs = np.linspace(-H, 0.0, nz + 1)
    if cells == "wedge":
        p = np.vstack([np.tile(m2.p, (1, nz + 1)), np.repeat(zs, n2)[None, :]])

        def node(i, k):  # layer by layer
            return i + k * n2
    else:
        # in-plane nodes in reverse Cuthill-McKee order, each through-thickness column
        # numbered together: a narrower matrix profile, a faster sparse factorization
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        nv = m2.t.shape[0]
        adj = csr_matrix(
            (np.ones(nv * nv * m2.t.shape[1]), (np.repeat(m2.t, nv, axis=0).ravel(), np.tile(m2.t, (nv, 1)).ravel())),
            shape=(n2, n2),
        )
        perm = np.asarray(reverse_cuthill_mckee(adj, symmetric_mode=True))
        rank = np.empty(n2, np.int64)
        rank[perm] = np.arange(n2)
        m2 = type(m2)(m2.p[:, perm].copy(), rank[m2.t])
        p = np.vstack([np.repeat(m2.p, nz + 1, axis=1), np.tile(zs, n2)[None, :]])

        def node(i, k):
            return i * (nz + 1) + k

    t = []
    for k in range(nz):
        lo, hi = node(m2.t, k), node(m2.t, k + 1)
        if cells == "wedge":
            t.append(np.vstack([lo, hi]))
        else:
            # scikit-fem's hex numbering: reference vertices (0,0,0), (0,0,1), (0,1,0),
            # (1,0,0), (0,1,1), (1,0,1), (1,1,0), (1,1,1) with ξ along a→b, η along a→d
            a, b, c, d = lo
            a1, b1, c1, d1 = hi
            t.append(np.vstack([a, a1, d, b, d1, b1, c, c1]))
    if cells == "wedge":
        return skfem.MeshWedge1(p, np.hstack(t))
    return skfem.MeshHex(p, np.hstack(t))
