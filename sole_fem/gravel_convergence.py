"""Mesh convergence of the contacting sole FEM on gravel.

On gravel the nodal contact of ``sole_fem.contact`` sees the stones only at the bottom
nodes: at the default 22 × 13 × 4 mesh they are 10 mm apart, the size of the stones,
and the stones poke through the bottom faces between nodes by millimetres
(``sole_fem.refine.face_penetration``). This study refines the footprint (x-y) at a
fixed 4 layers through the thickness (halving those changes the torque stiffness by
< 2 %) and, for each mesh, measures at F_z / F_z0 = 0.25 … 2 (centred CoP, the
``softsole compare`` gravel bed: seed 0, 10-20 mm stones) the compression, the torque
stiffness |∂τ_y/∂θ_y| and |∂τ_x/∂θ_x| of the preloaded sole, ∂x_CoP/∂θ_y, the
fraction of the bottom area in contact and the worst penetration between nodes; and
the flat-ground torque stiffness at F_z0 on the same mesh (the gravel/flat ratio).

``python -m sole_fem.gravel_convergence --out DIR [--meshes 22,13,4 44,26,4 ...]``
writes ``DIR/gravel_convergence.json``, ``.md`` and ``.png`` (atomically).

The adaptive study, ``--adaptive BASE LEVELS``, refines only where the stones touch:
:mod:`sole_fem.gravel_adaptive`.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from .atomic import save_figure, write_text
from .cli_args import nonneg_int, output_dir

RATIOS = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0)
DEFAULT_MESHES = ((22, 13, 4), (33, 20, 4), (44, 26, 4))
#: the sole's size (m) in both studies
SIZE = (0.224, 0.13, 0.02)
#: the per-load quantities compared between levels (the largest change of each is reported)
QUANTITIES = (
    "compression_m",
    "torque_stiffness_y",
    "torque_stiffness_x",
    "dxcop_dthy",
    "contact_area_fraction",
)


def _bed(seed: int):
    """The stone bed of both studies (the ``softsole compare`` gravel for seed 0)."""
    from .ground import GravelGround

    return GravelGround(seed=seed, extent=(-0.15, 0.15, -0.1, 0.1))


def _flat_torque_stiffness(mesh) -> tuple[float, float]:
    """|∂τ_y/∂θ_y|, |∂τ_x/∂θ_x| at F_z0 on flat ground, uniform box mesh ``mesh``."""
    from .contact import SoleContact
    from .linearize import wrench_jacobian
    from .material import Material
    from .mesh import box_mesh
    from .model import FZ0_DEFAULT

    flat = SoleContact(box_mesh(*SIZE, *mesh), Material(), model="neo_hookean")
    Jw = wrench_jacobian(flat, flat.solve(mu=[0, 0, FZ0_DEFAULT, 0, 0, 0]))
    return float(-Jw[4, 4]), float(-Jw[3, 3])


def _stiffness_row(sc, cm, res, ratio) -> dict:
    """One load's quantities of the module docstring (both studies; each adds its CPU
    time)."""
    from .linearize import wrench_jacobian
    from .model import dmu_dwrench
    from .refine import face_penetration

    Jw = wrench_jacobian(sc, res)
    Jm = dmu_dwrench(res.wrench) @ Jw
    return {
        "fz_over_fz0": ratio,
        "compression_m": float(-res.delta[2]),
        "torque_stiffness_y": float(-Jw[4, 4]),
        "torque_stiffness_x": float(-Jw[3, 3]),
        "dxcop_dthy": float(Jm[3, 4]),
        "contact_area_fraction": float(sc.area[res.active].sum() / sc.area.sum()),
        "max_penetration_between_nodes_m": float(face_penetration(cm, sc, res).max()),
    }


def study_mesh(mesh, seed: int = 0, ratios=RATIOS, progress=None) -> dict:
    """The gravel quantities of the module docstring on one (nx, ny, nz) box mesh."""
    from .contact import SoleContact
    from .material import Material
    from .model import FZ0_DEFAULT
    from .refine import ColumnMesh

    cm = ColumnMesh(SIZE, mesh)
    sc = SoleContact(cm, Material(), model="neo_hookean", ground=_bed(seed))
    rows = []
    for r in ratios:
        c0 = time.process_time()
        res = sc.solve(mu=[0, 0, r * FZ0_DEFAULT, 0, 0, 0])
        row = _stiffness_row(sc, cm, res, r)
        row["cpu_s"] = time.process_time() - c0  # the solve and its tangent
        rows.append(row)
        if progress:
            progress(mesh, rows[-1])
    flat_y, flat_x = _flat_torque_stiffness(mesh)
    return {
        "mesh": list(mesh),
        "nodes": int(cm.n_nodes),
        "seed": seed,
        "rows": rows,
        "flat_torque_stiffness_y": flat_y,
        "flat_torque_stiffness_x": flat_x,
    }


def markdown(results: list[dict], command: str) -> str:
    lines = [
        "# Sole FEM on gravel: mesh convergence",
        "",
        f"Made by `{command}`.",
        "",
        "Neo-Hookean sole (0.224 × 0.13 × 0.02 m, E = 0.32 MPa, ν = 0.31) on the gravel "
        "of `softsole compare` (seed 0, 10-20 mm stones), centred CoP, refined in x-y at "
        "4 layers.",
        "",
        "| mesh | nodes | F_z/F_z0 | compression (mm) | \\|∂τ_y/∂θ_y\\| (N·m/rad) | "
        "\\|∂τ_x/∂θ_x\\| | ∂x_CoP/∂θ_y (m/rad) | contact area | stones through the "
        "bottom between nodes (mm) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for res in results:
        for row in res["rows"]:
            lines.append(
                f"| {'x'.join(map(str, res['mesh']))} | {res['nodes']} | {row['fz_over_fz0']:g} | "
                f"{1e3 * row['compression_m']:.3f} | {row['torque_stiffness_y']:.0f} | "
                f"{row['torque_stiffness_x']:.0f} | {row['dxcop_dthy']:.3f} | "
                f"{100 * row['contact_area_fraction']:.1f} % | "
                f"{1e3 * row['max_penetration_between_nodes_m']:.2f} |"
            )
    lines += [
        "",
        "Flat ground, F_z0, same meshes: |∂τ_y/∂θ_y| = "
        + ", ".join(f"{r['flat_torque_stiffness_y']:.0f} ({'x'.join(map(str, r['mesh']))})" for r in results)
        + " N·m/rad; flat / gravel at F_z0: "
        + ", ".join(f"{r['flat_torque_stiffness_y'] / _at(r, 1.0)['torque_stiffness_y']:.2f}" for r in results)
        + ".",
        "",
    ]
    if len(results) > 1:
        a, b = results[-2], results[-1]
        ch = max(abs(_at(b, x)["torque_stiffness_y"] / _at(a, x)["torque_stiffness_y"] - 1) for x in RATIOS)
        lines += [
            f"Largest change of |∂τ_y/∂θ_y| from {'x'.join(map(str, a['mesh']))} to "
            f"{'x'.join(map(str, b['mesh']))}: {100 * ch:.1f} %.",
            "",
        ]
    return "\n".join(lines)


def _at(res, ratio):
    return next(r for r in res["rows"] if abs(r["fz_over_fz0"] - ratio) < 1e-12)


def plot(results: list[dict], path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for res in results:
        r = [row["fz_over_fz0"] for row in res["rows"]]
        label = "x".join(map(str, res["mesh"]))
        axes[0].plot(r, [row["torque_stiffness_y"] for row in res["rows"]], "o-", label=label)
        axes[1].plot(r, [100 * row["contact_area_fraction"] for row in res["rows"]], "o-", label=label)
    axes[0].set_xlabel("F_z / F_z0")
    axes[0].set_ylabel("|∂τ_y/∂θ_y| on gravel (N·m/rad)")
    axes[1].set_xlabel("F_z / F_z0")
    axes[1].set_ylabel("bottom area in contact (%)")
    for ax in axes:
        ax.legend(title="mesh")
    fig.tight_layout()
    out = save_figure(fig, path, dpi=110)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sole_fem.gravel_convergence", description="Mesh convergence of the sole FEM on gravel."
    )
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument(
        "--meshes",
        nargs="+",
        default=[",".join(map(str, m)) for m in DEFAULT_MESHES],
        help="meshes NX,NY,NZ (default %(default)s)",
    )
    parser.add_argument(
        "--adaptive",
        nargs=2,
        metavar=("BASE", "LEVELS"),
        help="the adaptive study instead: base mesh NX,NY,NZ and the number of refinements where the stones touch",
    )
    parser.add_argument(
        "--seed", type=nonneg_int("seed"), default=0, help="gravel bed (with --adaptive; default %(default)s)"
    )
    parser.add_argument(
        "--ratios",
        nargs="+",
        type=float,
        default=list(RATIOS),
        help="loads F_z/F_z0 (with --adaptive; default %(default)s)",
    )
    parser.add_argument("--margin", type=float, default=0.0, help="refinement margin, m (with --adaptive; default 0)")
    args = parser.parse_args(argv)
    if args.adaptive is not None:
        from .gravel_adaptive import main_adaptive

        return main_adaptive(parser, args)
    if args.seed != 0 or args.ratios != list(RATIOS) or args.margin != 0.0:
        parser.error("--seed, --ratios and --margin apply to --adaptive only")
    try:
        meshes = [tuple(int(v) for v in m.split(",")) for m in args.meshes]
        if any(len(m) != 3 or min(m) < 1 for m in meshes):
            raise ValueError
    except ValueError:
        parser.error(f"--meshes must be NX,NY,NZ triples of integers >= 1, got {args.meshes}")
    out = output_dir(parser, args.out)
    command = "python -m sole_fem.gravel_convergence --out DIR --meshes " + " ".join(args.meshes)
    results = []
    for m in meshes:
        results.append(
            study_mesh(
                m,
                progress=lambda mesh, row: print(
                    f"mesh {mesh} F_z/F_z0 {row['fz_over_fz0']:g}: |dtau_y/dtheta_y| "
                    f"{row['torque_stiffness_y']:.0f} N m/rad ({row['cpu_s']:.0f} s)",
                    flush=True,
                ),
            )
        )
        write_text(
            out / "gravel_convergence.json", json.dumps({"command": command, "results": results}, indent=2) + "\n"
        )
        write_text(out / "gravel_convergence.md", markdown(results, command))
        plot(results, out / "gravel_convergence.png")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
