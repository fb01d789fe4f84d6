"""Exports of the linear sole FEM.

(a) :func:`fem_data` / :func:`to_fem_interface`: nodes, elements, outward surface
    triangles, mass and stiffness matrices (scipy CSR, DOFs x, y, z interleaved per
    node) and the top/bottom node sets, in the layout of Exudyn's
    ``exudyn.FEM.FEMinterface`` (``nodes={'Position': (n, 3)}``,
    ``elements=[{'Name', 'Hex8': (ne, 8)}]`` in Abaqus C3D8 / VTK node order,
    ``surface=[{'Name', 'Trigs': (nt, 3)}]``, ``massMatrix``, ``stiffnessMatrix``,
    ``nodeSets=[{'Name', 'NodeNumbers', 'NodeWeights'}]``), for a reduced-order
    (FFRF / Craig–Bampton) flexible sole. Checked (tests): Exudyn's
    ``ComputeHurtyCraigBamptonModes`` with ``boundaryNodesList=[bottom, top]`` and RBE2
    gives static top-interface modes whose reduced stiffness is K6 — with the rotations
    of opposite sign (Exudyn's RBE2 rotation modes move a node at r by r × θ), i.e.
    S K6 S with S = diag(1, 1, 1, −1, −1, −1). Wedge meshes export their elements as
    ``'Wedge6'`` (Exudyn does not use them; nodes, surface, M and K suffice for FFRF).
(b) :func:`element_stress` / :func:`write_vtk`: a (deformed) mesh with displacement,
    per-element Cauchy stress (small strain) and von Mises stress, written atomically
    to VTK XML (``.vtu``) with meshio, for ParaView.

All quantities SI, in the sole frame (top-face centre origin, z up).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import skfem

from .atomic import atomic_path
from .linear import SoleMatrices, scalar_basis
from .material import Material

#: Abaqus C3D8 / VTK_HEXAHEDRON corner order: bottom face 0-1-2-3 counter-clockwise
#: seen from above, then the top face 4-5-6-7, as (sx, sy, sz) ∈ {0, 1}³ offsets.
HEX8_CORNERS = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]])
#: Our wedge (bottom triangle counter-clockwise seen from above, then the top one) →
#: VTK_WEDGE, whose first triangle's right-hand normal points away from the second.
WEDGE_TO_VTK = np.array([0, 2, 1, 3, 5, 4])


def hex8_elements(mesh) -> np.ndarray:
    """(ne, 8) hexahedra in C3D8 / VTK order.

    Each element's corners are classified by the signs of their offsets from the
    element centre along x, y, z, so the mesh must be (close to) aligned with the
    axes, as the sole meshes are; anything else raises ``ValueError``."""
    if not isinstance(mesh, skfem.MeshHex):
        raise ValueError(f"hex8_elements needs a MeshHex, got {type(mesh).__name__}")
    X = mesh.p[:, mesh.t]  # (3, 8, ne)
    bits = (X > X.mean(axis=1, keepdims=True)).astype(int)  # (3, 8, ne)
    code = bits[0] + 2 * bits[1] + 4 * bits[2]  # (8, ne)
    want = HEX8_CORNERS @ np.array([1, 2, 4])  # code of each C3D8 corner
    order = np.argsort(code, axis=0)  # local index of code 0..7 (if a permutation)
    if not np.all(np.sort(code, axis=0) == np.arange(8)[:, None]):
        raise ValueError("hex8_elements: an element is not aligned with the axes")
    local = order[want]  # (8, ne): local node of each C3D8 corner
    return np.take_along_axis(mesh.t, local, axis=0).T.copy()


def surface_triangles(mesh) -> np.ndarray:
    """(nt, 3) boundary triangles, counter-clockwise seen from outside (outward normal);
    quadrilateral faces are split in two."""
    facets = mesh.boundary_facets()
    out = []
    P = mesh.p.T
    for f in facets:
        nodes = mesh.facets[:, f]
        # wedge meshes store triangular facets with a repeated node
        _, first = np.unique(nodes, return_index=True)
        nodes = nodes[np.sort(first)]
        elem = mesh.f2t[0, f]
        centre = P[mesh.t[:, elem]].mean(axis=0)
        pts = P[nodes]
        if len(nodes) == 4:
            # order the quad cyclically around its centroid
            c = pts.mean(axis=0)
            n = np.linalg.svd(pts - c)[2][2]  # best-fit plane normal
            e1 = pts[0] - c
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(n, e1)
            ang = np.arctan2((pts - c) @ e2, (pts - c) @ e1)
            nodes = nodes[np.argsort(ang)]
            tris = [nodes[[0, 1, 2]], nodes[[0, 2, 3]]]
        else:
            tris = [nodes[:3]]
        for tri in tris:
            a, b, c3 = P[tri]
            normal = np.cross(b - a, c3 - a)
            if normal @ ((a + b + c3) / 3 - centre) < 0:
                tri = tri[[0, 2, 1]]
            out.append(tri)
    return np.array(out, dtype=int)


def _area_weights(P: np.ndarray, trigs: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Tributary area of each node in ``nodes`` over the surface triangles fully made of
    them, m² (one third of each triangle's area per corner)."""
    mask = np.zeros(len(P), bool)
    mask[nodes] = True
    sel = trigs[mask[trigs].all(axis=1)]
    area = 0.5 * np.linalg.norm(np.cross(P[sel[:, 1]] - P[sel[:, 0]], P[sel[:, 2]] - P[sel[:, 0]]), axis=1)
    w = np.zeros(len(P))
    np.add.at(w, sel.ravel(), np.repeat(area / 3, 3))
    return w[nodes]


def fem_data(mats: SoleMatrices) -> dict:
    """The FEMinterface fields as a plain dict (numpy / scipy only):
    ``nodes``, ``elements``, ``surface``, ``massMatrix``, ``stiffnessMatrix``, ``nodeSets``
    (``'top'``: bonded to the foot, ``'bottom'``: on the ground, with tributary-area
    weights in m²)."""
    if mats.M is None:
        raise ValueError("the exported FEM needs the mass matrix: assemble(..., with_mass=True)")
    mesh = mats.mesh
    P = mesh.p.T.copy()
    if isinstance(mesh, skfem.MeshHex):
        elements = [{"Name": "sole", "Hex8": hex8_elements(mesh)}]
    else:
        elements = [{"Name": "sole", "Wedge6": mesh.t.T.copy()}]
    trigs = surface_triangles(mesh)
    node_sets = [
        {"Name": name, "NodeNumbers": nodes.copy(), "NodeWeights": _area_weights(P, trigs, nodes)}
        for name, nodes in (("top", mats.top), ("bottom", mats.bottom))
    ]
    return {
        "nodes": {"Position": P},
        "elements": elements,
        "surface": [{"Name": "sole surface", "Trigs": trigs}],
        "massMatrix": mats.M.tocsr(),
        "stiffnessMatrix": mats.K.tocsr(),
        "nodeSets": node_sets,
    }


def to_fem_interface(mats: SoleMatrices):
    """An ``exudyn.FEM.FEMinterface`` filled with :func:`fem_data` (imports exudyn)."""
    from exudyn.FEM import FEMinterface

    data = fem_data(mats)
    fem = FEMinterface()
    fem.metaData = {"source": "sole_fem (scikit-fem linear elasticity)"}
    fem.nodes = data["nodes"]
    fem.elements = data["elements"]
    fem.surface = data["surface"]
    fem.massMatrix = data["massMatrix"]
    fem.stiffnessMatrix = data["stiffnessMatrix"]
    fem.nodeSets = data["nodeSets"]
    return fem


# ---------------------------------------------------------------------- stress
def element_stress(mesh, material: Material, u: np.ndarray) -> np.ndarray:
    """(ne, 6) small-strain Cauchy stress per element (volume average over its
    quadrature points), Pa, Voigt order xx, yy, zz, yz, xz, xy; ``u`` (3n,) nodal
    displacements, m, interleaved x, y, z."""
    u = np.asarray(u, float)
    if u.shape != (3 * mesh.p.shape[1],):
        raise ValueError(f"displacement must have shape ({3 * mesh.p.shape[1]},), got {u.shape}")
    sb = scalar_basis(mesh)
    G = np.stack([sb.basis[a][0].grad for a in range(len(sb.basis))], axis=0)  # (a, i, e, q)
    ue = u.reshape(-1, 3)[mesh.t]  # (a, e, j)
    grad = np.einsum("aieq,aej->eqji", G, ue)  # ∂u_j/∂x_i at (e, q) → [j, i]
    eps = 0.5 * (grad + np.swapaxes(grad, -1, -2))
    dx = sb.dx
    eps = np.einsum("eqij,eq->eij", eps, dx) / dx.sum(axis=1)[:, None, None]
    tr = np.trace(eps, axis1=1, axis2=2)
    sig = 2 * material.lame_mu * eps + material.lame_lambda * tr[:, None, None] * np.eye(3)
    return np.column_stack([sig[:, 0, 0], sig[:, 1, 1], sig[:, 2, 2], sig[:, 1, 2], sig[:, 0, 2], sig[:, 0, 1]])


def von_mises(stress6: np.ndarray) -> np.ndarray:
    """von Mises stress, Pa, from (…, 6) Voigt stresses (xx, yy, zz, yz, xz, xy)."""
    s = np.asarray(stress6, float)
    xx, yy, zz, yz, xz, xy = (s[..., k] for k in range(6))
    return np.sqrt(0.5 * ((xx - yy) ** 2 + (yy - zz) ** 2 + (zz - xx) ** 2) + 3 * (yz**2 + xz**2 + xy**2))


def write_vtk(
    path, mesh, u=None, material: Material | None = None, deformed: bool = True, point_data: dict | None = None
) -> Path:
    """Write the sole mesh to VTK XML (``.vtu``) atomically.

    ``u`` (3n,) nodal displacements, m: written as point data ``displacement``; with
    ``deformed`` the points are moved by it; with a ``material`` the cell data
    ``stress`` (Voigt xx, yy, zz, yz, xz, xy, Pa) and ``von_mises`` (Pa) are added.
    """
    import meshio

    path = Path(path)
    if path.suffix != ".vtu":
        raise ValueError(f"VTK output must end in .vtu, got {path.name!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    pts = mesh.p.T.copy()
    if isinstance(mesh, skfem.MeshHex):
        cells = [("hexahedron", hex8_elements(mesh))]
    elif isinstance(mesh, skfem.MeshWedge1):
        cells = [("wedge", mesh.t[WEDGE_TO_VTK].T.copy())]
    else:
        raise ValueError(f"unsupported mesh type {type(mesh).__name__}")
    pdata, cdata = dict(point_data or {}), {}
    if u is not None:
        u = np.asarray(u, float)
        if u.shape != (3 * len(pts),):
            raise ValueError(f"displacement must have shape ({3 * len(pts)},), got {u.shape}")
        U = u.reshape(-1, 3)
        pdata["displacement"] = U
        if deformed:
            pts = pts + U
        if material is not None:
            s = element_stress(mesh, material, u)
            cdata = {"stress": [s], "von_mises": [von_mises(s)]}
    out = meshio.Mesh(pts, cells, point_data=pdata, cell_data=cdata)
    with atomic_path(path, suffix=".vtu") as tmp:
        meshio.write(tmp, out, file_format="vtu")
    return path
