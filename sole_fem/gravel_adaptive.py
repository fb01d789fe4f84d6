"""Mesh convergence of the contacting sole FEM on gravel, refined where the stones touch.

The adaptive study (:func:`study_adaptive`; the command line is
``python -m sole_fem.gravel_convergence --out DIR --adaptive BASE LEVELS``) refines only
where the stones touch: from the box mesh BASE (a :class:`sole_fem.refine.ColumnMesh`
with no split), it solves at every load, splits the columns that have a node in
contact or a stone poking through their bottom face at *any* of the loads (the union:
one mesh serves all loads, so the stiffness-vs-load curve of a level comes from one
discretisation, and level k + 1 is a refinement of level k), and repeats LEVELS
times: under the stones the cells are 2^k times finer than BASE after k levels, while
the columns between the stones stay coarse. No ring of neighbours is added
(``refine_where_touching(..., ring=False)``): a node in contact already marks the four
columns around it, and with the ring the refined zone covers the whole footprint on
gravel (the stones are everywhere under the sole). Each level reports the uniform
study's quantities, the CPU time per solve, and the contact nodes that lie on no
finest-level column (where the refinement lags the contact). It writes
``DIR/gravel_adaptive.{json,md,png}`` (``gravel_adaptive_seedN.*`` for seed N > 0)
after every level (``levels_done`` in the JSON; the Markdown says so while the run is
not finished), so a run stopped during a costly last level keeps the levels before it.

The quantities per load, the stone bed and the flat-ground reference are those of the
uniform study, :mod:`sole_fem.gravel_convergence`.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from .atomic import save_figure, write_text
from .cli_args import output_dir
from .gravel_convergence import QUANTITIES, RATIOS, SIZE, _at, _bed, _flat_torque_stiffness, _stiffness_row

__all__ = ["study_adaptive", "level_changes", "last_changes", "markdown_adaptive", "plot_adaptive", "main_adaptive"]


def _row(sc, cm, res, ratio, cpu) -> dict:
    """The adaptive study's row: the shared quantities, the contact's node counts, the
    Newton iterations and the solve's CPU time."""
    return {
        **_stiffness_row(sc, cm, res, ratio),
        "contact_nodes": int(res.active.sum()),
        "contact_nodes_off_finest": int(contact_off_finest(cm, sc, res).sum()),
        "iterations": int(res.iterations),
        "cpu_s": cpu,
    }


def contact_off_finest(cm, sc, res):
    """(n_active,) bool: the nodes in contact in ``res`` that are a corner of no
    finest-level column of ``cm`` (where the refinement lags the contact)."""
    import numpy as np

    on_finest = np.zeros(cm.n_nodes, bool)
    for lv, i, j, k in cm.cells:
        if lv == cm.max_level:
            on_finest[[cm._corners[(i * k + a * k, j * k + b * k)] for a in (0, 1) for b in (0, 1)]] = True
    return ~on_finest[sc.node_ids[sc.bottom[res.active]]]


def study_adaptive(
    base=(22, 13, 4),
    levels: int = 3,
    seed: int = 0,
    ratios=RATIOS,
    margin: float = 0.0,
    flat=True,
    progress=None,
    on_level=None,
) -> dict:
    """The adaptive study of the module docstring: ``levels`` refinements of the
    ``base`` box mesh where the stones touch at any load of ``ratios``; per level the
    mesh size and the quantities of :func:`study_mesh` at every load. ``flat``: also
    the flat-ground |∂τ/∂θ| at F_z0 on the uniform box mesh of twice ``base``'s x-y
    resolution (flat ground needs no local refinement: 2589-2601 N·m/rad from 22 × 13
    to 66 × 39 in the uniform study). ``on_level(study)``, if given, is called after
    each level with the study so far (``levels_done`` = the levels solved), e.g. to
    write it: a long run that is stopped keeps its finished levels."""
    from .contact import SoleContact
    from .material import Material
    from .model import FZ0_DEFAULT
    from .refine import ColumnMesh, refine_where_touching

    g = _bed(seed)
    ratios = sorted(ratios)
    out: dict = {"base": list(base), "levels": levels, "seed": seed, "margin_m": margin, "ratios": list(ratios)}
    if flat:
        fm = (2 * base[0], 2 * base[1], base[2])
        flat_y, flat_x = _flat_torque_stiffness(fm)
        out.update(flat_mesh=list(fm), flat_torque_stiffness_y=flat_y, flat_torque_stiffness_x=flat_x)
    cm = ColumnMesh(SIZE, base)
    out_levels: list[dict] = []
    for level in range(levels + 1):
        sc = SoleContact(cm, Material(), model="neo_hookean", ground=g)
        rows, results = [], []
        for r in ratios:
            c0 = time.process_time()
            # each load solved from rest, as in study_mesh: started from the previous
            # load's state instead, Newton can end on another active set (nodes touching
            # with ~0 force) and the tangent with it (+1.7 % at 0.75 F_z0 on 22 x 13 x 4)
            res = sc.solve(mu=[0, 0, r * FZ0_DEFAULT, 0, 0, 0])
            rows.append(_row(sc, cm, res, r, time.process_time() - c0))
            results.append(res)
            if progress:
                progress(level, cm, rows[-1])
        by_level: dict[int, int] = {}
        for lv, _, _ in cm.leaves:
            by_level[lv] = by_level.get(lv, 0) + 1
        out_levels.append(
            {
                "level": level,
                "max_leaf_level": int(cm.max_level),
                "nodes": int(cm.n_nodes),
                "independent_nodes": int(len(sc.node_ids)),
                "leaves": len(cm.leaves),
                "leaves_by_level": {str(k): v for k, v in sorted(by_level.items())},
                "rows": rows,
            }
        )
        out.update(results=out_levels, levels_done=level, changes_last_two=last_changes(out_levels))
        if on_level:
            on_level(out)
        if level < levels:
            cm = refine_where_touching(cm, sc, results, margin=margin, ring=False)
    return out


def level_changes(a: dict, b: dict) -> dict:
    """Per quantity, the relative change b / a − 1 at each load (level dicts of
    :func:`study_adaptive`, same loads)."""
    return {q: [rb[q] / ra[q] - 1 for ra, rb in zip(a["rows"], b["rows"], strict=True)] for q in QUANTITIES}


def last_changes(levels: list[dict]) -> dict:
    """Per quantity, the largest |relative change| over the loads between the last two
    levels, and the load where it is (empty with one level)."""
    if len(levels) < 2:
        return {}
    ch = level_changes(levels[-2], levels[-1])
    ratios = [r["fz_over_fz0"] for r in levels[-1]["rows"]]
    out = {}
    for q, v in ch.items():
        i = max(range(len(v)), key=lambda n: abs(v[n]))
        out[q] = {"max_abs": abs(v[i]), "at_fz_over_fz0": ratios[i]}
    return out


def _mesh_label(lv: dict, base) -> str:
    return f"level {lv['level']} ({'x'.join(str(b << lv['max_leaf_level']) for b in base[:2])} under the stones)"


def markdown_adaptive(study: dict, command: str) -> str:
    base = study["base"]
    lv_all = study["results"]
    lines = [
        "# Sole FEM on gravel: adaptive refinement where the stones touch",
        "",
        f"Made by `{command}`"
        + (
            "."
            if study.get("levels_done", study["levels"]) == study["levels"]
            else f" (levels 0-{study['levels_done']} of {study['levels']} finished when these files were written)."
        ),
        "",
        "Neo-Hookean sole (0.224 × 0.13 × 0.02 m, E = 0.32 MPa, ν = 0.31) on the gravel "
        f"of `softsole compare` (seed {study['seed']}, 10-20 mm stones), centred CoP. Base "
        f"mesh {'x'.join(map(str, base))} (`sole_fem.refine.ColumnMesh`); each level splits "
        "in x-y the columns with a node in contact, or with a stone through their bottom "
        f"face between nodes (margin {1e3 * study['margin_m']:g} mm), at any of the loads "
        "(one mesh for all loads), no ring of neighbours, 2:1 balanced; "
        f"{base[2]} layers through the thickness throughout.",
        "",
        r"| level | nodes | leaves (by level) | F_z/F_z0 | compression (mm) | \|∂τ_y/∂θ_y\| "
        r"(N·m/rad) | \|∂τ_x/∂θ_x\| | ∂x_CoP/∂θ_y (m/rad) | contact area | stones through the "
        "bottom between nodes (mm) | contact nodes off the finest leaves | CPU (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for lv in lv_all:
        leaves = f"{lv['leaves']} (" + ", ".join(f"{k}: {v}" for k, v in lv["leaves_by_level"].items()) + ")"
        for row in lv["rows"]:
            lines.append(
                f"| {lv['level']} ({'x'.join(str(b << lv['max_leaf_level']) for b in base[:2])}) | "
                f"{lv['nodes']} | {leaves} | {row['fz_over_fz0']:g} | "
                f"{1e3 * row['compression_m']:.3f} | {row['torque_stiffness_y']:.0f} | "
                f"{row['torque_stiffness_x']:.0f} | {row['dxcop_dthy']:.3f} | "
                f"{100 * row['contact_area_fraction']:.1f} % | "
                f"{1e3 * row['max_penetration_between_nodes_m']:.2f} | "
                f"{row['contact_nodes_off_finest']} of {row['contact_nodes']} | {row['cpu_s']:.0f} |"
            )
    lines += ["", "The level column gives the cell count the finest leaves would have over the whole footprint.", ""]
    if len(lv_all) > 1:
        lines += [
            "Change of |∂τ_y/∂θ_y| from each level to the next, per load (%):",
            "",
            "| levels | " + " | ".join(f"{r:g} F_z0" for r in study["ratios"]) + " |",
            "|---|" + "---|" * len(study["ratios"]),
        ]
        for a, b in zip(lv_all, lv_all[1:]):
            ch = level_changes(a, b)["torque_stiffness_y"]
            lines.append(f"| {a['level']} → {b['level']} | " + " | ".join(f"{100 * c:+.1f}" for c in ch) + " |")
        names = {
            "compression_m": "compression",
            "torque_stiffness_y": "|∂τ_y/∂θ_y|",
            "torque_stiffness_x": "|∂τ_x/∂θ_x|",
            "dxcop_dthy": "∂x_CoP/∂θ_y",
            "contact_area_fraction": "contact area",
        }
        a, b = lv_all[-2], lv_all[-1]
        lines += [
            "",
            f"Largest change between the last two levels ({a['level']} → {b['level']}), over the loads: "
            + "; ".join(
                f"{names[q]} {100 * c['max_abs']:.1f} % (at {c['at_fz_over_fz0']:g} F_z0)"
                for q, c in study["changes_last_two"].items()
            )
            + ".",
            "",
        ]
    if "flat_torque_stiffness_y" in study:
        fl = study["flat_torque_stiffness_y"]
        ratios = [
            f"{fl / _at(lv, 1.0)['torque_stiffness_y']:.2f}"
            for lv in lv_all
            if any(abs(r["fz_over_fz0"] - 1.0) < 1e-12 for r in lv["rows"])
        ]
        lines += [
            f"Flat ground, F_z0, box mesh {'x'.join(map(str, study['flat_mesh']))}: |∂τ_y/∂θ_y| = {fl:.0f} "
            f"N·m/rad, |∂τ_x/∂θ_x| = {study['flat_torque_stiffness_x']:.0f}"
            + (
                f"; flat / gravel at F_z0 per level: {', '.join(ratios)}."
                if ratios
                else " (F_z0 is not among the loads)."
            ),
            "",
        ]
    return "\n".join(lines)


def plot_adaptive(study: dict, path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lv_all = study["results"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for lv in lv_all:
        r = [row["fz_over_fz0"] for row in lv["rows"]]
        label = _mesh_label(lv, study["base"])
        axes[0].plot(r, [row["torque_stiffness_y"] for row in lv["rows"]], "o-", label=label)
        axes[1].plot(r, [100 * row["contact_area_fraction"] for row in lv["rows"]], "o-", label=label)
    for n, r in enumerate(study["ratios"]):
        axes[2].plot(
            [lv["nodes"] for lv in lv_all],
            [lv["rows"][n]["torque_stiffness_y"] for lv in lv_all],
            "o-",
            label=f"{r:g} F_z0",
        )
    axes[0].set_xlabel("F_z / F_z0")
    axes[0].set_ylabel("|∂τ_y/∂θ_y| on gravel (N·m/rad)")
    axes[1].set_xlabel("F_z / F_z0")
    axes[1].set_ylabel("bottom area in contact (%)")
    axes[2].set_xscale("log")
    axes[2].set_xlabel("nodes")
    axes[2].set_ylabel("|∂τ_y/∂θ_y| (N·m/rad)")
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    axes[2].legend(fontsize=8, title="load")
    fig.suptitle(
        f"adaptive refinement where the stones touch, base {'x'.join(map(str, study['base']))}, seed {study['seed']}"
    )
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


def main_adaptive(parser, args) -> int:
    """``python -m sole_fem.gravel_convergence --adaptive BASE LEVELS ...``: checks the
    options (usage errors through ``parser``), runs :func:`study_adaptive` and writes its
    files after every level."""
    try:
        base = tuple(int(v) for v in args.adaptive[0].split(","))
        levels = int(args.adaptive[1])
        if len(base) != 3 or min(base) < 1 or levels < 0:
            raise ValueError
    except ValueError:
        parser.error(
            f"--adaptive needs BASE as NX,NY,NZ integers >= 1 and LEVELS an integer >= 0, got {' '.join(args.adaptive)}"
        )
    if not all(0 < r <= 4 for r in args.ratios) or len(set(args.ratios)) != len(args.ratios):
        parser.error(f"--ratios must be distinct loads F_z/F_z0 in (0, 4], got {args.ratios}")
    if not 0 <= args.margin < 0.005:
        parser.error(f"--margin must be in [0, 0.005) m, got {args.margin}")
    out = output_dir(parser, args.out)
    command = f"python -m sole_fem.gravel_convergence --out DIR --adaptive {args.adaptive[0]} {levels}"
    if args.seed != 0:
        command += f" --seed {args.seed}"
    if args.ratios != list(RATIOS):
        command += " --ratios " + " ".join(f"{r:g}" for r in args.ratios)
    if args.margin != 0.0:
        command += f" --margin {args.margin:g}"
    stem = "gravel_adaptive" if args.seed == 0 else f"gravel_adaptive_seed{args.seed}"

    def progress(level, cm, row):
        print(
            f"seed {args.seed} level {level} ({cm.n_nodes} nodes, {len(cm.leaves)} leaves) F_z/F_z0 "
            f"{row['fz_over_fz0']:g}: |dtau_y/dtheta_y| {row['torque_stiffness_y']:.0f} N m/rad, contact "
            f"{100 * row['contact_area_fraction']:.1f} % ({row['cpu_s']:.0f} s)",
            flush=True,
        )

    def write(study):  # after every level: a stopped run keeps the levels it finished
        study = {**study, "command": command}
        write_text(out / f"{stem}.json", json.dumps(study, indent=2) + "\n")
        write_text(out / f"{stem}.md", markdown_adaptive(study, command))
        plot_adaptive(study, out / f"{stem}.png")

    study_adaptive(
        base, levels, seed=args.seed, ratios=args.ratios, margin=args.margin, progress=progress, on_level=write
    )
    return 0
