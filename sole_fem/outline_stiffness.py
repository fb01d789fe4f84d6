"""K6, J(μ0) and δ0 of a sole of any outline (``softsole stiffness --outline FILE``).

The same computation as :func:`sole_fem.stiffness.compute_stiffness` for the box, on a
hexahedral mesh of the outline (:func:`sole_fem.mesh.outline_mesh` with
``cells="hex"``: Triangle's quality triangulation, every triangle split into three
quadrilaterals, extruded through the foam thickness), so that both the linear plate
stiffness K6 and the preloaded contact FEM (``"contact_neo_hookean"``) run on it.

Sole frame: the outline is moved so that the reference point — by default the area
centroid of the sole (``origin="centroid"``), or the file's own origin
(``origin="file"``, e.g. the ankle's projection drawn in CAD) — is the sole-frame
origin on the top face, where the box has the centre of its top face: K6, J and δ0 are
taken there, x forward, y left, z up. The reference point must lie inside the outline's
convex hull (the nominal CoP is there).

Mesh family (as ``sole_fem.convergence`` for the box): level k has k layers through the
thickness H and in-plane elements of edge h = a H / k (aspect a = 2), so the default
(level 4) is h = H / 2, 4 layers — the box's default density. :func:`run_outline_study`
refines it and applies the box's criterion — K6 within ``tol`` (1 %) of the next level
and of the finest — with each entry's change measured against its row and column scale,
|ΔK_ij| / √(K_ii K_jj) (:func:`scaled_change`). For the symmetric box the couplings that
are not zero are of the order of that scale and the two measures agree; an asymmetric
foot has couplings (e.g. F_z–θ_x about the centroid) that nearly cancel, whose own
relative change is large while their effect on the sole is not.

The ``SoleModel``'s ``length`` and ``width`` are the outline's bounding box (what the
rectangular consumers — the controller's support polygons, the simulated ``bed``
sole — see); ``meta["outline"]`` keeps the polygon itself in the sole frame.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .checks import positive
from .material import Material
from .model import GRAVITY
from .outline import Outline
from .stiffness import DEFAULT_MASS, DEFAULT_SIZE, StiffnessResult, check_jacobian_method, solve_stiffness

#: Layers through the thickness of the default outline mesh (level 4 of the family).
DEFAULT_LAYERS = 4
#: Element aspect ratio a of the mesh family: in-plane edge h = a H / layers.
ASPECT = 2.0
ORIGINS = ("centroid", "file")


def level_mesh(level: int, thickness: float, aspect: float = ASPECT) -> tuple[float, int]:
    """(in-plane edge h (m), layers) of refinement ``level`` (≥ 1) for foam thickness H (m)."""
    if isinstance(level, bool) or int(level) != level or level < 1:
        raise ValueError(f"refinement level must be an integer ≥ 1, got {level!r}")
    return aspect * float(thickness) / int(level), int(level)


def reference_point(outline: Outline, origin: str = "centroid") -> np.ndarray:
    """(x, y) of the sole-frame origin in the outline's own frame, m (module docstring)."""
    if not isinstance(outline, Outline):
        raise ValueError(f"outline must be a sole_fem.outline.Outline, got {type(outline).__name__}")
    if origin not in ORIGINS:
        raise ValueError(f"origin must be one of {ORIGINS}, got {origin!r}")
    ref = outline.centroid if origin == "centroid" else np.zeros(2)
    if not outline.contains(ref):
        raise ValueError(
            f"{outline.source or 'outline'}: the reference point (the file's origin) is outside "
            "the outline's convex hull; allowed: a point the sole can stand on (or origin 'centroid')"
        )
    return ref


def place_outline(outline: Outline, origin: str = "centroid") -> Outline:
    """The outline in the sole frame: moved so that the reference point is at (0, 0)."""
    return outline.translated(*(-reference_point(outline, origin)))


def outline_hex_mesh(outline: Outline, thickness: float, element_size: float, layers: int, origin: str = "centroid"):
    """The hexahedral sole mesh of an outline (see :func:`sole_fem.mesh.outline_mesh`), in
    the sole frame. The mesh is made in the outline's own frame and then moved, so the
    choice of reference point does not change the mesh."""
    from .mesh import outline_mesh

    ref = reference_point(outline, origin)
    mesh = outline_mesh(outline, thickness, h=element_size, nz=layers, cells="hex")
    p = mesh.p.copy()
    p[:2] -= ref[:, None]
    return type(mesh)(p, mesh.t)


@dataclass
class OutlineStiffnessResult(StiffnessResult):
    """:class:`StiffnessResult` of an outline sole; ``mesh_divisions`` is (layers,),
    plus the in-plane ``element_size`` (m), the placed ``outline`` and the reference
    point ``origin_in_file`` (m, in the file's frame)."""

    element_size: float = 0.0
    layers: int = 0
    outline: Outline | None = None
    origin_in_file: tuple = (0.0, 0.0)

    def to_json_dict(self) -> dict:
        d = super().to_json_dict()
        d["mesh"] = {
            "nodes": self.n_nodes,
            "elements": self.n_elements,
            "type": "hex",
            "element_size_m": self.element_size,
            "layers": self.layers,
        }
        o = self.outline
        assert o is not None  # set by compute_outline_stiffness
        d["outline"] = {
            "source": o.source,
            "area_m2": o.area,
            "bounds_m": o.bounds.tolist(),
            "n_holes": len(o.holes),
            "origin_in_file_m": list(self.origin_in_file),
        }
        d["reference_point"] = "the outline's reference point (sole frame origin) on the top face, x forward, z up"
        return d


def compute_outline_stiffness(
    outline: Outline,
    thickness: float = DEFAULT_SIZE[2],
    material: Material | None = None,
    mass: float = DEFAULT_MASS,
    element_size: float | None = None,
    layers: int = DEFAULT_LAYERS,
    jacobian_method: str | None = None,
    origin: str = "centroid",
) -> OutlineStiffnessResult:
    """K6, J(μ0), δ0 of a sole of the given outline.

    Args:
        outline: the footprint (:func:`sole_fem.outline.read_outline`), m.
        thickness: foam thickness H, m (smaller than the outline's length and width).
        material: foam (default: the paper's E = 0.32 MPa, ν = 0.31).
        mass: robot mass M, kg; F_z0 = M g / 2.
        element_size: in-plane element edge h, m (default H / 2, level 4 of the family).
        layers: hexahedra through the thickness (default 4).
        jacobian_method: a key of ``sole_fem.stiffness.JACOBIAN_METHODS``.
        origin: the reference point, ``"centroid"`` or ``"file"`` (module docstring).
    """
    t0 = time.perf_counter()
    material = material or Material()
    H = positive("thickness", thickness)
    mass = positive("mass", mass)
    placed = place_outline(outline, origin)
    L, W = placed.size
    if H >= min(L, W):
        raise ValueError(
            f"sole thickness H = {H} m must be smaller than the outline's length {L:.4g} m and width {W:.4g} m"
        )
    h = H / 2 if element_size is None else positive("element_size", element_size)
    if isinstance(layers, bool) or int(layers) != layers or layers < 1:
        raise ValueError(f"layers must be an integer ≥ 1, got {layers!r}")
    layers = int(layers)
    method = check_jacobian_method(jacobian_method)
    mesh = outline_hex_mesh(outline, H, h, layers, origin)
    if mesh.t.shape[1] > 200_000:
        raise ValueError(
            f"the mesh has {mesh.t.shape[1]} elements; at most 200000 are allowed "
            "(a larger element size or fewer layers)"
        )
    fz0 = mass * GRAVITY / 2.0
    shift = outline.centroid if origin == "centroid" else np.zeros(2)
    return solve_stiffness(
        OutlineStiffnessResult,
        mesh,
        material,
        (L, W, H),
        fz0,
        method,
        t0,
        mesh_meta={"element_size": h, "layers": layers},
        meta={
            "reference_point": f"the outline's {origin} on the sole's top face",
            "outline": {**placed.to_dict(), "origin": origin, "origin_in_file_m": shift.tolist()},
            "generator": "sole_fem.outline_stiffness.compute_outline_stiffness",
        },
        mesh_divisions=(layers,),
        element_size=h,
        layers=layers,
        outline=placed,
        origin_in_file=tuple(float(v) for v in shift),
    )


def outline_K6(
    outline: Outline,
    thickness: float,
    element_size: float,
    layers: int,
    material: Material | None = None,
    origin: str = "centroid",
) -> tuple[np.ndarray, int]:
    """(K6 (6, 6), nodes) of the linear bonded sole on one outline mesh (no contact solve)."""
    from .linear import plate_stiffness

    mesh = outline_hex_mesh(outline, positive("thickness", thickness), element_size, layers, origin)
    return plate_stiffness(material or Material(), mesh), int(mesh.p.shape[1])


def scaled_change(K_coarse: np.ndarray, K_fine: np.ndarray) -> float:
    """max_ij |K_coarse − K_fine|_ij / √(K_fine,ii K_fine,jj): the change of K6 with every
    entry measured in its row and column scale (on the diagonal: the relative change)."""
    d = np.sqrt(np.abs(np.diag(K_fine)))
    return float(np.max(np.abs(K_coarse - K_fine) / np.outer(d, d)))


def run_outline_study(
    outline: Outline,
    thickness: float = DEFAULT_SIZE[2],
    material: Material | None = None,
    levels=range(2, 6),
    aspect: float = ASPECT,
    tol: float = 0.01,
    origin: str = "centroid",
    progress: bool = False,
):
    """K6 on each level of the outline mesh family and the convergence criterion of the
    module docstring: returns a ``sole_fem.convergence.ConvergenceStudy`` whose
    ``divisions`` are (h in mm, layers) per level and whose changes are
    :func:`scaled_change`."""
    from .convergence import ConvergenceStudy, refinement_levels

    levels, it = refinement_levels(levels, progress, "K6 convergence (outline)")
    divs, nodes, Ks, times = [], [], [], []
    for k in it:
        h, nz = level_mesh(k, thickness, aspect)
        t0 = time.perf_counter()
        K, n = outline_K6(outline, thickness, h, nz, material, origin)
        times.append(time.perf_counter() - t0)
        Ks.append(K)
        nodes.append(n)
        divs.append((round(1e3 * h, 6), nz))
    changes = [scaled_change(Ks[i], Ks[i + 1]) for i in range(len(Ks) - 1)]
    to_finest = [scaled_change(K, Ks[-1]) for K in Ks]
    chosen = next((levels[i] for i, c in enumerate(changes) if c < tol and to_finest[i] < tol), None)
    return ConvergenceStudy(levels, divs, nodes, Ks, times, changes, to_finest, tol, chosen)
