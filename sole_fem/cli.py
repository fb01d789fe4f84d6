"""``softsole stiffness``: K6, J(μ0) and δ0 of a foam sole from the linear FEM.

    softsole stiffness [--young PA] [--poisson NU] [--size L W H] [--mass KG]
                       [--mesh NX NY NZ] [--jacobian METHOD] [--json] [--out FILE]
    softsole stiffness --outline FILE [--outline-units m|cm|mm|in] [--origin centroid|file]
                       [--thickness H] [--element-size M] [--layers N] [--check-convergence] ...

``--out FILE`` saves the resulting sole model (``SoleModel`` JSON, loadable with
``SoleModel.from_json``) atomically; it is checked to be writable before any
computation. ``--json`` prints one object with the results, their ``units`` and the
``inputs`` it was computed from (E, ν, size, mass, mesh, method).

``--outline FILE``: the sole's own footprint from CAD (SVG, DXF or CSV; a closed polygon
with optional holes, ``sole_fem.outline``) instead of the L × W rectangle, meshed with
hexahedra (``sole_fem.outline_stiffness``); ``--check-convergence`` also computes K6 on
the next finer mesh of the family and reports the change (the 1 % criterion).

The mesh is checked before any work: NX, NY >= 2 (the contact solve needs 3 x 3
bottom nodes at least), NZ >= 1, and the memory it needs (:func:`memory_estimate`,
from measured peaks) must fit in what the machine has free (else a one-line
refusal, exit status 2). Meshes above ``TICKER_DOFS`` unknowns print their size and
estimate and show the elapsed time while they run.
"""

from __future__ import annotations

import json
import threading
from typing import Any

import numpy as np

REFERENCE = (
    "reference point: centre of the sole's top face (sole frame origin); "
    "x forward, y left, z up; order x, y, z, rx, ry, rz"
)


def register(subparsers) -> None:
    from .outline import UNITS
    from .outline_stiffness import DEFAULT_LAYERS, ORIGINS
    from .stiffness import DEFAULT_JACOBIAN_METHOD, DEFAULT_MASS, DEFAULT_MESH, DEFAULT_SIZE, JACOBIAN_METHODS

    p = subparsers.add_parser(
        "stiffness",
        help="FEM stiffness of the foam sole: K6, J(mu0), delta0",
        description="Linear FEM of the foam sole bonded between the rigid foot and flat ground: "
        "the 6x6 plate stiffness K6, the Jacobian J(mu0) = dmu/ddelta at the nominal load "
        "and the nominal deformation delta0. " + REFERENCE + ".",
    )
    p.add_argument(
        "--young", type=float, default=0.32e6, metavar="PA", help="Young's modulus, Pa (default %(default)g)"
    )
    p.add_argument(
        "--poisson", type=float, default=0.31, metavar="NU", help="Poisson's ratio, in (-1, 0.5) (default %(default)g)"
    )
    p.add_argument(
        "--size",
        type=float,
        nargs=3,
        default=None,
        metavar=("L", "W", "H"),
        help=f"sole length, width, thickness, m (default {list(DEFAULT_SIZE)})",
    )
    p.add_argument(
        "--mass",
        type=float,
        default=DEFAULT_MASS,
        metavar="KG",
        help="robot mass, kg; F_z0 = M g / 2 (default %(default)g)",
    )
    p.add_argument(
        "--mesh",
        type=float,
        nargs=3,
        default=None,
        metavar=("NX", "NY", "NZ"),
        help=f"hex elements along x, y, z (default {list(DEFAULT_MESH)})",
    )
    g = p.add_argument_group("the sole's own outline (instead of the L x W rectangle)")
    g.add_argument(
        "--outline",
        metavar="FILE",
        help="closed polygon with optional holes: .svg, .dxf or .csv (x,y per line, rings "
        "separated by blank lines, each ending on its first point)",
    )
    g.add_argument(
        "--outline-units",
        choices=list(UNITS),
        default="mm",
        help="length of one drawing unit of the outline file (default %(default)s)",
    )
    g.add_argument(
        "--origin",
        choices=list(ORIGINS),
        default="centroid",
        help="sole-frame origin (reference point of K6 and J): the outline's area centroid "
        "or the file's (0, 0) (default %(default)s)",
    )
    g.add_argument(
        "--thickness", type=float, metavar="H", default=None, help=f"foam thickness, m (default {DEFAULT_SIZE[2]:g})"
    )
    g.add_argument(
        "--element-size", type=float, metavar="M", default=None, help="in-plane element edge, m (default thickness / 2)"
    )
    g.add_argument(
        "--layers",
        type=float,
        metavar="N",
        default=None,
        help=f"hexahedra through the thickness (default {DEFAULT_LAYERS})",
    )
    g.add_argument(
        "--check-convergence", action="store_true", help="also compute K6 on the next finer mesh and report the change"
    )
    p.add_argument(
        "--jacobian",
        choices=sorted(JACOBIAN_METHODS),
        default=DEFAULT_JACOBIAN_METHOD,
        help="how J(mu0) and delta0 are obtained (default %(default)s)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="FILE", help="save the sole model (SoleModel JSON) to FILE")
    p.set_defaults(func=run_stiffness)


def _mesh_counts(values) -> tuple[int, int, int]:
    out = []
    for name, v, lo in zip(("NX", "NY", "NZ"), values, (2, 2, 1)):
        if not np.isfinite(v) or v != int(v) or v < lo:
            why = " (the contact solve needs at least 3 x 3 bottom nodes)" if lo == 2 else ""
            raise ValueError(f"--mesh {name} must be an integer >= {lo}{why}, got {v:g}")
        out.append(int(v))
    return out[0], out[1], out[2]


#: Peak memory of ``softsole stiffness`` (MB above the ~80 MB interpreter) at
#: 60 x 36 x 10 elements (74481 unknowns), and its growth exponent in the number of
#: unknowns, per J(μ0) method — measured with ``benchmarks/bench_stiffness_memory.py``
#: (contact 2.4 GB, linear 1.5 GB there; sparse factorizations grow faster than linearly).
MEMORY_MODEL = {"contact_neo_hookean": (2414.0, 1.4), "linear_chain_rule": (1483.0, 1.6)}
_MODEL_DOFS = 3 * 61 * 37 * 11
#: Above this many unknowns the command shows what it is doing while it runs (~30 s).
TICKER_DOFS = 20_000


def n_unknowns(mesh) -> int:
    """Displacement unknowns of an NX x NY x NZ hex mesh: 3 per node."""
    nx, ny, nz = mesh
    return 3 * (nx + 1) * (ny + 1) * (nz + 1)


def memory_estimate(mesh, method: str) -> float:
    """Estimated peak memory (bytes) of ``softsole stiffness`` on ``mesh`` (see
    :data:`MEMORY_MODEL`): anchored at the largest measured mesh and within 3 % of the
    measured peak at 44 x 26 x 8; it under-estimates mid-size meshes (by up to 30 %
    at 22 x 13 x 4 and 32 x 19 x 6), which are far below any machine's memory."""
    peak, exponent = MEMORY_MODEL.get(method, max(MEMORY_MODEL.values()))
    return (80.0 + peak * (n_unknowns(mesh) / _MODEL_DOFS) ** exponent) * 2**20


class _Elapsed:
    """An elapsed-time line (tqdm, on stderr) while a long solve runs."""

    def __init__(self, desc: str, enabled: bool):
        self.desc, self.enabled = desc, enabled

    def __enter__(self):
        if not self.enabled:
            return self
        from tqdm import tqdm

        self._bar = tqdm(total=None, desc=self.desc, bar_format="{desc}: {elapsed} elapsed", leave=False)
        self._done = threading.Event()

        def tick():
            while not self._done.wait(1.0):
                self._bar.refresh()

        self._thread = threading.Thread(target=tick, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        if self.enabled:
            self._done.set()
            self._thread.join()
            self._bar.close()
        return False


UNITS = {
    "K6": "N/m (force per translation), N/rad (force per rotation), N (moment per translation), "
    "N·m/rad (moment per rotation); rows and columns x, y, z, rx, ry, rz",
    "J": "rows mu = F_x, F_y, F_z [N], x_CoP, y_CoP [m], Gamma_z [N·m]; columns delta = "
    "p_x, p_y, p_z [m], theta_x, theta_y, theta_z [rad]",
    "delta0": "m, m, m, rad, rad, rad",
    "fz0": "N",
    "wall_time_s": "s",
    "young": "Pa",
    "poisson": "-",
    "size": "m (L, W, H)",
    "mass": "kg",
    "mesh": "hex elements (NX, NY, NZ)",
}


def _fmt(matrix: np.ndarray) -> str:
    return "\n".join("  " + " ".join(f"{v:13.5g}" for v in row) for row in np.atleast_2d(matrix))


def _print_sole(result, reference: str) -> None:
    """K6, J(μ0) and δ0 of a stiffness result, as both stiffness commands print them."""
    print(f"K6 (wrench on the foot plate per unit plate displacement; N/m, N/rad, N m/rad), {reference}:")
    print(_fmt(result.K6))
    print(
        "J(mu0) = dmu/ddelta, mu = [F_x, F_y, F_z, x_CoP, y_CoP, Gamma_z] (sole on foot), "
        f"delta = [p, theta] of the foot (method: {result.jacobian_method}):"
    )
    print(_fmt(result.J))
    print("delta0 (m, rad): " + " ".join(f"{v:.5g}" for v in result.delta0))


def run_stiffness(args) -> int:
    import sys

    from .atomic import check_output_file
    from .material import Material
    from .resources import check_memory, format_bytes
    from .stiffness import DEFAULT_MESH, DEFAULT_SIZE, compute_stiffness

    if getattr(args, "outline", None):
        return run_outline_stiffness(args)
    for flag, value in (
        ("--outline-units", args.outline_units != "mm"),
        ("--origin", args.origin != "centroid"),
        ("--thickness", args.thickness is not None),
        ("--element-size", args.element_size is not None),
        ("--layers", args.layers is not None),
        ("--check-convergence", args.check_convergence),
    ):
        if value:
            raise ValueError(
                f"{flag} applies to --outline FILE only; the rectangular sole takes --size L W H and --mesh NX NY NZ"
            )
    args.size = list(DEFAULT_SIZE) if args.size is None else args.size
    args.mesh = list(DEFAULT_MESH) if args.mesh is None else args.mesh
    material = Material(E=args.young, nu=args.poisson)
    mesh = _mesh_counts(args.mesh)
    if args.out is not None:
        check_output_file(args.out, what="--out")
    estimate = memory_estimate(mesh, args.jacobian)
    check_memory(
        estimate,
        f"--mesh {' '.join(map(str, mesh))} ({n_unknowns(mesh)} unknowns)",
        "a coarser mesh; the default 22 13 4 is converged to 1 %",
    )
    big = n_unknowns(mesh) > TICKER_DOFS
    if big:
        print(
            f"softsole stiffness: mesh {'x'.join(map(str, mesh))}, {n_unknowns(mesh)} unknowns, "
            f"about {format_bytes(estimate)} of memory; this may take minutes",
            file=sys.stderr,
            flush=True,
        )
    with _Elapsed(f"softsole stiffness ({args.jacobian})", enabled=big):
        result = compute_stiffness(
            material=material, size=tuple(args.size), mass=args.mass, mesh=mesh, jacobian_method=args.jacobian
        )
    if args.out:
        result.sole_model.to_json(args.out)
    if args.json:
        data = result.to_json_dict()
        data["inputs"] = {
            "young": material.E,
            "poisson": material.nu,
            "size": [float(v) for v in args.size],
            "mass": float(args.mass),
            "mesh": list(mesh),
            "jacobian_method": args.jacobian,
        }
        data["units"] = UNITS
        print(json.dumps(data))
        return 0
    L, W, H = args.size
    print(
        f"foam sole {L:g} x {W:g} x {H:g} m, E = {material.E:g} Pa, nu = {material.nu:g}; "
        f"F_z0 = {result.fz0:.4g} N (M = {args.mass:g} kg)"
    )
    print(f"mesh: {result.n_nodes} nodes, {result.n_elements} hex elements {'x'.join(map(str, result.mesh_divisions))}")
    _print_sole(result, REFERENCE)
    print(f"wall time: {result.wall_time_s:.3f} s")
    if args.out:
        print(f"saved sole model to {args.out}")
    return 0


def run_outline_stiffness(args) -> int:
    """``softsole stiffness --outline FILE``: the same outputs for the sole's own outline."""
    from .material import Material
    from .outline import read_outline
    from .outline_stiffness import DEFAULT_LAYERS, compute_outline_stiffness, outline_K6, scaled_change
    from .stiffness import DEFAULT_SIZE

    if args.size is not None:
        raise ValueError(
            "--size does not apply with --outline (length and width come from the outline); "
            "give the foam thickness with --thickness H"
        )
    if args.mesh is not None:
        raise ValueError("--mesh does not apply with --outline; give --element-size M and --layers N")
    layers = DEFAULT_LAYERS
    if args.layers is not None:
        if not np.isfinite(args.layers) or args.layers != int(args.layers) or args.layers < 1:
            raise ValueError(f"--layers must be an integer >= 1, got {args.layers:g}")
        layers = int(args.layers)
    thickness = DEFAULT_SIZE[2] if args.thickness is None else args.thickness
    material = Material(E=args.young, nu=args.poisson)
    if args.out is not None:
        from .atomic import check_output_file

        check_output_file(args.out, what="--out")
    outline = read_outline(args.outline, units=args.outline_units)
    result = compute_outline_stiffness(
        outline,
        thickness=thickness,
        material=material,
        mass=args.mass,
        element_size=args.element_size,
        layers=layers,
        jacobian_method=args.jacobian,
        origin=args.origin,
    )
    conv: dict[str, Any] | None = None
    if args.check_convergence:
        h2, n2 = result.element_size * layers / (layers + 1), layers + 1
        K_fine, nodes_fine = outline_K6(outline, thickness, h2, n2, material, args.origin)
        change = scaled_change(result.K6, K_fine)
        conv = {
            "next_mesh": {"element_size_m": h2, "layers": n2, "nodes": nodes_fine},
            "max_scaled_change": change,
            "tol": 0.01,
            "converged": bool(change < 0.01),
        }
    if args.out:
        result.sole_model.to_json(args.out)
    if args.json:
        d = result.to_json_dict()
        if conv is not None:
            d["convergence"] = conv
        print(json.dumps(d))
        return 0
    o = result.outline
    assert o is not None  # compute_outline_stiffness always sets it
    L, W = o.size
    print(
        f"foam sole of outline {args.outline}: {L:.4g} x {W:.4g} m (bounding box), area {o.area:.5g} m^2, "
        f"{len(o.holes)} hole(s), H = {thickness:g} m, E = {material.E:g} Pa, nu = {material.nu:g}; "
        f"F_z0 = {result.fz0:.4g} N (M = {args.mass:g} kg)"
    )
    x0, y0 = result.origin_in_file
    print(f"sole-frame origin: the outline's {args.origin}, at ({x0:.6g}, {y0:.6g}) m in the file's frame")
    print(
        f"mesh: {result.n_nodes} nodes, {result.n_elements} hex elements, element size "
        f"{result.element_size:.4g} m, {result.layers} layers"
    )
    ref = "reference point: the sole-frame origin on the top face; x forward, y left, z up; order x, y, z, rx, ry, rz"
    _print_sole(result, ref)
    if conv is not None:
        nm = conv["next_mesh"]
        verdict = "converged" if conv["converged"] else "NOT converged: refine (--element-size, --layers)"
        print(
            f"convergence: K6 changes by {100 * conv['max_scaled_change']:.2f} % on the next mesh "
            f"({nm['element_size_m']:.4g} m, {nm['layers']} layers, {nm['nodes']} nodes): {verdict} "
            f"(criterion 1 %)"
        )
    print(f"wall time: {result.wall_time_s:.3f} s")
    if args.out:
        print(f"saved sole model to {args.out}")
    return 0
