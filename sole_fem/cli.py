"""``softsole stiffness``: K6, J(μ0) and δ0 of a foam sole from the linear FEM.

    softsole stiffness [--young PA] [--poisson NU] [--size L W H] [--mass KG]
                       [--mesh NX NY NZ] [--jacobian METHOD] [--json] [--out FILE]

``--out FILE`` saves the resulting sole model (``SoleModel`` JSON, loadable with
``SoleModel.from_json``) atomically.
"""
from __future__ import annotations

import json

import numpy as np

REFERENCE = ("reference point: centre of the sole's top face (sole frame origin); "
             "x forward, y left, z up; order x, y, z, rx, ry, rz")


def register(subparsers) -> None:
    from .stiffness import DEFAULT_JACOBIAN_METHOD, DEFAULT_MASS, DEFAULT_MESH, DEFAULT_SIZE, JACOBIAN_METHODS

    p = subparsers.add_parser(
        "stiffness",
        help="FEM stiffness of the foam sole: K6, J(mu0), delta0",
        description="Linear FEM of the foam sole bonded between the rigid foot and flat ground: "
        "the 6x6 plate stiffness K6, the Jacobian J(mu0) = dmu/ddelta at the nominal load "
        "and the nominal deformation delta0. " + REFERENCE + ".",
    )
    p.add_argument("--young", type=float, default=0.32e6, metavar="PA",
                   help="Young's modulus, Pa (default %(default)g)")
    p.add_argument("--poisson", type=float, default=0.31, metavar="NU",
                   help="Poisson's ratio, in (-1, 0.5) (default %(default)g)")
    p.add_argument("--size", type=float, nargs=3, default=list(DEFAULT_SIZE), metavar=("L", "W", "H"),
                   help="sole length, width, thickness, m (default %(default)s)")
    p.add_argument("--mass", type=float, default=DEFAULT_MASS, metavar="KG",
                   help="robot mass, kg; F_z0 = M g / 2 (default %(default)g)")
    p.add_argument("--mesh", type=float, nargs=3, default=list(DEFAULT_MESH), metavar=("NX", "NY", "NZ"),
                   help="hex elements along x, y, z (default %(default)s)")
    p.add_argument("--jacobian", choices=sorted(JACOBIAN_METHODS), default=DEFAULT_JACOBIAN_METHOD,
                   help="how J(mu0) and delta0 are obtained (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="FILE", help="save the sole model (SoleModel JSON) to FILE")
    p.set_defaults(func=run_stiffness)


def _mesh_counts(values) -> tuple[int, int, int]:
    out = []
    for name, v in zip(("NX", "NY", "NZ"), values):
        if not np.isfinite(v) or v != int(v) or v < 1:
            raise ValueError(f"--mesh {name} must be an integer >= 1, got {v:g}")
        out.append(int(v))
    return tuple(out)


def _fmt(matrix: np.ndarray) -> str:
    return "\n".join("  " + " ".join(f"{v:13.5g}" for v in row) for row in np.atleast_2d(matrix))


def run_stiffness(args) -> int:
    from .material import Material
    from .stiffness import compute_stiffness

    material = Material(E=args.young, nu=args.poisson)
    result = compute_stiffness(material=material, size=tuple(args.size), mass=args.mass,
                               mesh=_mesh_counts(args.mesh), jacobian_method=args.jacobian)
    if args.out:
        result.sole_model.to_json(args.out)
    if args.json:
        print(json.dumps(result.to_json_dict()))
        return 0
    L, W, H = args.size
    print(f"foam sole {L:g} x {W:g} x {H:g} m, E = {material.E:g} Pa, nu = {material.nu:g}; "
          f"F_z0 = {result.fz0:.4g} N (M = {args.mass:g} kg)")
    print(f"mesh: {result.n_nodes} nodes, {result.n_elements} hex elements "
          f"{'x'.join(map(str, result.mesh_divisions))}")
    print(f"K6 (wrench on the foot plate per unit plate displacement; N/m, N/rad, N m/rad), {REFERENCE}:")
    print(_fmt(result.K6))
    print("J(mu0) = dmu/ddelta, mu = [F_x, F_y, F_z, x_CoP, y_CoP, Gamma_z] (sole on foot), "
          f"delta = [p, theta] of the foot (method: {result.jacobian_method}):")
    print(_fmt(result.J))
    print("delta0 (m, rad): " + " ".join(f"{v:.5g}" for v in result.delta0))
    print(f"wall time: {result.wall_time_s:.3f} s")
    if args.out:
        print(f"saved sole model to {args.out}")
    return 0
