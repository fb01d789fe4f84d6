"""Sole meshes refined where the ground touches: a quadtree of hex columns.

The structured box mesh (``sole_fem.mesh.box_mesh``) has its bottom nodes 10 mm apart
at the default 22 × 13 cells, the size of the gravel's stones: a stone between two
nodes is invisible to the nodal contact of ``sole_fem.contact``. Refining the whole
mesh is costly (the 20 mm foam has ~1600 nodes at 22 × 13 × 4, ~7000 at 44 × 26 × 4),
and only where the stones touch does the bottom need to follow them.

:class:`ColumnMesh`: the footprint split into ``nx × ny`` base cells, each a leaf of a
quadtree refined by halving in x and y (2:1 balanced: edge neighbours differ by at
most one level), every leaf extruded through the ``nz`` layers of the thickness into
hexahedra. Where a fine leaf meets a coarse one, the fine leaf's corner at the middle
of the coarse edge is a *hanging node*: its displacement is the mean of the coarse
edge's two end nodes (exact for the trilinear field on the coarse side), so the mesh
is conforming in displacement. :meth:`ColumnMesh.constraints` gives that as a sparse
``T`` with ``u_all = T u_independent``; ``sole_fem.contact.SoleContact`` takes a
:class:`ColumnMesh` and solves on the independent nodes (hanging nodes never carry a
contact constraint: they lie where the refinement stops, one leaf away from contact).

:func:`refine_where_touching` adapts a mesh to a contact solve: it splits every leaf
whose bottom face holds a node in contact, or under which the ground, sampled at 4 × 4
points per face, comes within ``margin`` of the deformed face (contact detection finer
than the nodes), plus the leaves next to those, and balances.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import skfem

__all__ = ["ColumnMesh", "face_penetration", "refine_where_touching", "touching_leaves"]

#: skfem's MeshHex local corner order as (x, y, z) bits.
_HEX_CORNERS = ((0, 0, 0), (0, 1, 0), (1, 0, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1), (1, 0, 1), (1, 1, 1))


class ColumnMesh:
    """A footprint quadtree of hex columns (SI units, sole frame: top at z = 0).

    Args:
        size: (L, W, H) m; base: (nx, ny, nz) base cells and layers.
        leaves: set of (level, i, j) quadtree leaves (default: the base cells);
            a leaf of level ℓ covers base-cell fraction 2^-ℓ in x and y.
    Attributes: ``mesh`` (``skfem.MeshHex`` with every node, hanging ones included),
        ``hanging`` (dict node → (parent a, parent b)), ``max_level``.
    """

    def __init__(self, size, base, leaves=None):
        self.size = tuple(float(v) for v in size)
        self.base = tuple(int(v) for v in base)
        nx, ny, _ = self.base
        self.leaves = set(leaves) if leaves is not None else {(0, i, j) for i in range(nx) for j in range(ny)}
        self._balance()
        self._build()

    # ---------------------------------------------------------------- quadtree
    def _leaf_at(self, level, i, j):
        """The leaf containing the level-``level`` cell (i, j), or None outside."""
        nx, ny, _ = self.base
        while level >= 0:
            if (level, i, j) in self.leaves:
                return (level, i, j)
            level, i, j = level - 1, i // 2, j // 2
        return None

    def _balance(self):
        """Split leaves until edge neighbours differ by at most one level."""
        nx, ny, _ = self.base
        changed = True
        while changed:
            changed = False
            for lv, i, j in sorted(self.leaves, key=lambda t: -t[0]):
                if lv < 2:
                    continue
                for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                    a, b = i + di, j + dj
                    if not (0 <= a < nx << lv and 0 <= b < ny << lv):
                        continue
                    nb = self._leaf_at(lv, a, b)
                    if nb is not None and nb[0] < lv - 1:
                        self.split(nb, balance=False)
                        changed = True
                if changed:
                    break

    def split(self, leaf, balance: bool = True):
        """Split ``leaf`` into its four children."""
        lv, i, j = leaf
        self.leaves.discard(leaf)
        for a in (0, 1):
            for b in (0, 1):
                self.leaves.add((lv + 1, 2 * i + a, 2 * j + b))
        if balance:
            self._balance()

    # ------------------------------------------------------------------- mesh
    def _build(self):
        L, W, H = self.size
        nx, ny, nz = self.base
        self.max_level = max(lv for lv, _, _ in self.leaves)
        s = 1 << self.max_level  # lattice units per base cell
        leaves = sorted(self.leaves)
        corners = {}
        cells = []
        for lv, i, j in leaves:
            k = s >> lv
            c = [(i * k + a * k, j * k + b * k) for a in (0, 1) for b in (0, 1)]
            cells.append((lv, i, j, k))
            for p in c:
                corners.setdefault(p, len(corners))
        pts = np.array(sorted(corners, key=corners.get), dtype=float)  # lattice (I, J)
        n2 = len(pts)
        xy = np.column_stack([-L / 2 + pts[:, 0] * L / (nx * s), -W / 2 + pts[:, 1] * W / (ny * s)])
        zs = np.linspace(-H, 0.0, nz + 1)
        p = np.vstack([np.tile(xy.T, (1, nz + 1)), np.repeat(zs, n2)[None, :]])
        t = []
        for _lv, i, j, k in cells:
            for layer in range(nz):
                t.append([corners[(i * k + bx * k, j * k + by * k)] + (layer + bz) * n2 for bx, by, bz in _HEX_CORNERS])
        self.mesh = skfem.MeshHex(p, np.ascontiguousarray(np.array(t, dtype=np.int64).T))
        # hanging lattice points: the midpoint of a leaf edge used as another leaf's corner
        hang2 = {}
        for _lv, i, j, k in cells:
            if k < 2:
                continue
            x0, y0 = i * k, j * k
            for a, b in (
                ((x0, y0), (x0 + k, y0)),
                ((x0, y0 + k), (x0 + k, y0 + k)),
                ((x0, y0), (x0, y0 + k)),
                ((x0 + k, y0), (x0 + k, y0 + k)),
            ):
                m = ((a[0] + b[0]) // 2, (a[1] + b[1]) // 2)
                if m in corners:
                    hang2[corners[m]] = (corners[a], corners[b])
        self.hanging = {
            h + layer * n2: (pa + layer * n2, pb + layer * n2)
            for h, (pa, pb) in hang2.items()
            for layer in range(nz + 1)
        }
        self.cells = cells
        self._corners = corners
        self._n2 = n2
        self._lattice = pts
        self._scale = s

    @property
    def n_nodes(self) -> int:
        return int(self.mesh.p.shape[1])

    def independent(self) -> np.ndarray:
        """Node ids that are not hanging."""
        keep = np.ones(self.n_nodes, bool)
        keep[list(self.hanging)] = False
        return np.flatnonzero(keep)

    def constraints(self) -> sp.csr_matrix:
        """T (3 n_all × 3 n_independent): ``u_all = T u_independent``, DOFs x, y, z
        interleaved per node (hanging nodes: the mean of their edge's end nodes,
        resolved recursively)."""
        ind = self.independent()
        col = -np.ones(self.n_nodes, dtype=np.int64)
        col[ind] = np.arange(len(ind))

        def weights(n):
            if col[n] >= 0:
                return {int(col[n]): 1.0}
            a, b = self.hanging[n]
            out = {}
            for q in (a, b):
                for c, w in weights(q).items():
                    out[c] = out.get(c, 0.0) + 0.5 * w
            return out

        rows, cols, vals = [], [], []
        for n in range(self.n_nodes):
            for c, w in weights(n).items():
                for d in range(3):
                    rows.append(3 * n + d)
                    cols.append(3 * c + d)
                    vals.append(w)
        return sp.csr_matrix((vals, (rows, cols)), shape=(3 * self.n_nodes, 3 * len(ind)))

    def leaf_of_element(self) -> np.ndarray:
        """(n_elements,) index into ``self.cells`` of each hexahedron's column."""
        nz = self.base[2]
        return np.repeat(np.arange(len(self.cells)), nz)

    def leaf_rect(self, c):
        """(x0, x1, y0, y1) of column ``c`` (index into ``self.cells``), m."""
        L, W, _ = self.size
        nx, ny, _ = self.base
        lv, i, j, k = self.cells[c]
        s = self._scale
        dx, dy = L / (nx * s), W / (ny * s)
        return (-L / 2 + i * k * dx, -L / 2 + (i + 1) * k * dx, -W / 2 + j * k * dy, -W / 2 + (j + 1) * k * dy)


def face_penetration(cm: ColumnMesh, sc, res) -> np.ndarray:
    """(n_columns,) how far [m] the ground rises above each column's deformed bottom
    face between its nodes in ``res`` (a ``ContactResult`` of ``sc`` on ``cm``),
    sampled at 4 × 4 points per face (≤ 0: no stone pokes through; > 0: the nodal
    contact misses a stone there)."""
    U = (sc.T @ res.u).reshape(-1, 3) if sc.T is not None else res.u.reshape(-1, 3)
    P = cm.mesh.p.T
    o = (np.arange(4) + 0.5) / 4
    out = np.empty(len(cm.cells))
    for c, (_lv, i, j, k) in enumerate(cm.cells):
        x0, x1, y0, y1 = cm.leaf_rect(c)
        ids = [cm._corners[(i * k + a * k, j * k + b * k)] for a in (0, 1) for b in (0, 1)]
        z = P[ids, 2] + U[ids, 2]  # deformed bottom-face corners, order (a, b)
        X, Y = np.meshgrid(x0 + o * (x1 - x0), y0 + o * (y1 - y0), indexing="ij")
        fu, fv = (X - x0) / (x1 - x0), (Y - y0) / (y1 - y0)
        zf = z[0] * (1 - fu) * (1 - fv) + z[1] * (1 - fu) * fv + z[2] * fu * (1 - fv) + z[3] * fu * fv
        out[c] = float(np.max(sc.ground_height(X, Y) - zf))
    return out


def touching_leaves(cm: ColumnMesh, sc, res, margin: float = 0.0) -> set:
    """The leaves (level, i, j) of ``cm`` whose bottom face has a node in contact in
    ``res`` (a ``sole_fem.contact.ContactResult`` of ``sc``, the ``SoleContact`` on
    ``cm``, or a sequence of them: the union), or under which the ground, sampled at
    4 × 4 points per face, rises to within ``margin`` [m] of the deformed face
    (:func:`face_penetration`)."""
    results = [res] if not isinstance(res, (list, tuple)) else list(res)
    marked = set()
    for r in results:
        in_contact = np.zeros(cm.n_nodes, bool)
        in_contact[sc.node_ids[sc.bottom[r.active]]] = True
        pen = face_penetration(cm, sc, r)
        for c, (lv, i, j, k) in enumerate(cm.cells):
            ids = [cm._corners[(i * k + a * k, j * k + b * k)] for a in (0, 1) for b in (0, 1)]
            if in_contact[ids].any() or pen[c] > -margin:
                marked.add((lv, i, j))
    return marked


def refine_where_touching(cm: ColumnMesh, sc, res, margin: float = 0.0, ring: bool = True) -> ColumnMesh:
    """A finer :class:`ColumnMesh`: the columns of ``cm`` whose bottom face has a node in
    contact in ``res`` (a ``sole_fem.contact.ContactResult`` of ``sc``, the
    ``SoleContact`` on ``cm``; or a sequence of them, e.g. one per load: the union), or
    under which the ground, sampled at 4 × 4 points per face, rises to within ``margin``
    [m] of the deformed face (:func:`face_penetration`), are split (with their edge
    neighbours if ``ring``), then balanced (:func:`touching_leaves`)."""
    marked = touching_leaves(cm, sc, res, margin)
    out = ColumnMesh(cm.size, cm.base, cm.leaves)
    todo = set(marked)
    if ring:
        nx, ny, _ = cm.base
        for lv, i, j in marked:
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = i + di, j + dj
                    if 0 <= a < nx << lv and 0 <= b < ny << lv:
                        nb = out._leaf_at(lv, a, b)
                        if nb is not None and nb[0] == lv:
                            todo.add(nb)
    for leaf in todo:
        if leaf in out.leaves:
            out.split(leaf, balance=False)
    out._balance()
    out._build()
    return out
