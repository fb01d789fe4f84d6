"""Convergence of the bed sole's gravel contact in the terrain sampling.

The bed sole (``cosim.soles.bed_sole``) touches the terrain through 12 × 7 patches of
18.7 × 18.6 mm; each patch's contact is the integral of the foam's response over its
cell, by the midpoint rule on ``n × n`` sub-points (``cosim.patch_quadrature``;
default :data:`cosim.soles.BED_SUBDIVISIONS`). The sampling changes how finely the
stones are seen, not the patches (the same 84 contacts, the same calibrated springs
up to the patches' own second moment of area, ≤ 0.2 % in k_n).

This study puts one foot on a stone bed at a fixed orientation and x-y position,
lowers it until the ground carries the nominal load F_z0 (bisection on the frame
height, static contact, fresh friction state), and compares the ground's wrench on
the foot at ``n × n`` sub-points with the same at ``2n × 2n`` (at the height where
``2n`` carries F_z0) and, optionally, with a fine reference sampling (at the height
where the reference carries F_z0):

- force ``|ΔF| / |F|``;
- moment at the sole-frame origin ``|ΔM| / (F_z L / 2)`` (F_z L/2: the largest moment
  the foot carries);
- centre of pressure ``|ΔCoP|`` in x-y [m].

Per bed: two x-y sites drawn from the bed's seed in ±0.1 m, and at each the four
poses of :data:`POSES` (level, 20 mrad of pitch, 20 mrad of roll, shifted by half a
patch in x and y). ``tests/test_point_contact.py`` runs this check on two beds.

Command line: ``python -m cosim.bed_gravel_convergence [--seeds 0 1 ...]
[--subsamples 4 5 6 7] [--reference 32] [--out DIR]`` writes
``bed_gravel_convergence.json``, ``.md`` and ``.png`` (worst difference per bed and
sampling).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from sole_fem.cli_args import nonneg_int, output_dir

__all__ = ["POSES", "AIM", "worst_rows", "study", "write_results", "main"]

#: (name, shift in patch pitches (x, y), ZYX angles (yaw, pitch, roll) [rad])
POSES = (
    ("level", (0.0, 0.0), (0.0, 0.0, 0.0)),
    ("pitch 20 mrad", (0.0, 0.0), (0.0, 0.02, 0.0)),
    ("roll 20 mrad", (0.0, 0.0), (0.0, 0.0, 0.02)),
    ("shifted half a patch", (0.5, 0.5), (0.0, 0.0, 0.0)),
)
#: the aim: force and moment within 2 %, CoP within 1 mm
AIM = {"force_rel": 0.02, "moment_rel": 0.02, "cop_m": 1e-3}
EXTENT = (-0.3, 0.3, -0.25, 0.25)  # bed extent [m]: the foot's sites are within ±0.1 m
SITES = 2  # x-y sites per bed


def height_for_load(contact, R, xy, fz, lo, hi, iters: int = 50) -> float:
    """Sole-frame height [m] at which one foot (rotation ``R``, x-y position ``xy``)
    carries the vertical load ``fz`` [N] on ``contact`` (a one-foot
    ``PointSoleContact``; bisection in [lo, hi], static, fresh contact state)."""
    z = np.zeros((1, 3))
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        contact.reset()
        f = contact.evaluate(R[None], np.array([[xy[0], xy[1], mid]]), z, z, linearize=False).wrench[0, 2]
        lo, hi = (mid, hi) if f > fz else (lo, mid)
    return 0.5 * (lo + hi)


def _wrench(contact, R, xy, h):
    z = np.zeros((1, 3))
    contact.reset()
    r = contact.evaluate(R[None], np.array([[xy[0], xy[1], h]]), z, z, linearize=False)
    return np.array(r.wrench[0]), np.array(r.cop[0])


def _differences(a, b, length: float) -> dict:
    (wa, ca), (wb, cb) = a, b
    return {
        "force_rel": float(np.linalg.norm(wa[:3] - wb[:3]) / np.linalg.norm(wb[:3])),
        "moment_rel": float(np.linalg.norm(wa[3:] - wb[3:]) / (wb[2] * length / 2)),
        "cop_m": float(np.linalg.norm(ca[:2] - cb[:2])),
    }


def worst_rows(
    sole_model, seed: int, subsamples=(5,), reference: int | None = None, resolution: float | None = None
) -> list[dict]:
    """Per pose of one stone bed (seed ``seed``) and per sampling ``n`` in
    ``subsamples``: the differences of ``n × n`` against ``2n × 2n`` (``"vs_fine"``)
    and, if ``reference`` is given, against ``reference × reference``
    (``"vs_reference"``), and the load the finer sampling carries at its height (F_z0
    up to the bisection). ``resolution``: the terrain's height-field grid [m]
    (default ``cosim.terrain.DEFAULT_RESOLUTION``, the walks' own)."""
    from cosim.point_contact import PointSoleContact
    from cosim.soles import bed_sole
    from cosim.terrain import DEFAULT_RESOLUTION, as_height_field
    from cosim.zyx_angles import rotation_zyx
    from sole_fem.ground import GravelGround

    g = GravelGround(seed=seed, extent=EXTENT)
    res = DEFAULT_RESOLUTION if resolution is None else float(resolution)
    hf = as_height_field(g, resolution=res)
    ks = sorted({k for n in subsamples for k in (n, 2 * n)} | ({reference} if reference else set()))
    contacts = {k: PointSoleContact(bed_sole(sole_model, n_sub=(k, k)), hf, n_feet=1) for k in ks}
    patch = contacts[ks[0]].sole.patch
    if patch is None:  # pragma: no cover - bed_sole always sets its cell size
        raise RuntimeError("the bed sole has no patch size")
    dx, dy = patch
    fz0, L = sole_model.fz0, sole_model.length
    lo, hi = g.z - 0.01, g.z + 0.03
    rng = np.random.default_rng(seed)
    rows = []
    for site, xy0 in enumerate(rng.uniform(-0.1, 0.1, (SITES, 2))):
        for name, (sx, sy), ang in POSES:
            R = rotation_zyx(*ang)
            xy = xy0 + np.array([sx * dx, sy * dy])
            needed = {2 * n for n in subsamples} | ({reference} if reference else set())
            heights = {k: height_for_load(contacts[k], R, xy, fz0, lo, hi) for k in sorted(needed)}
            for n in subsamples:
                h = heights[2 * n]
                fine = _wrench(contacts[2 * n], R, xy, h)
                row = {
                    "seed": int(seed),
                    "site": site,
                    "xy_m": [float(v) for v in xy],
                    "pose": name,
                    "n": int(n),
                    "grid_m": res,
                    "fine_fz_N": float(fine[0][2]),
                    "vs_fine": _differences(_wrench(contacts[n], R, xy, h), fine, L),
                }
                if reference:
                    row["reference_n"] = int(reference)
                    h = heights[reference]
                    row["vs_reference"] = _differences(
                        _wrench(contacts[n], R, xy, h), _wrench(contacts[reference], R, xy, h), L
                    )
                rows.append(row)
    return rows


def worst(rows, n: int, key: str = "vs_fine") -> dict:
    """The largest difference of each kind over the rows of sampling ``n``."""
    sel = [r[key] for r in rows if r["n"] == n and key in r]
    return {k: max(d[k] for d in sel) for k in AIM}


def within_aim(d: dict) -> bool:
    return all(d[k] < AIM[k] for k in AIM)


def study(
    seeds=(0, 1, 2, 3, 4), subsamples=(5,), reference: int | None = 32, sole_model=None, progress=True, resolution=None
) -> list:
    """:func:`worst_rows` over the beds ``seeds`` (tqdm progress per bed)."""
    from tqdm import tqdm

    from sole_fem.model import SoleModel

    sm = sole_model if sole_model is not None else SoleModel.default()
    rows: list[dict] = []
    for seed in tqdm(list(seeds), desc="stone beds", unit="bed", disable=not progress):
        rows += worst_rows(sm, int(seed), subsamples, reference, resolution)
    return rows


def _table(rows, seeds, subsamples, key):
    head = "| bed | " + " | ".join(f"{n} x {n}: force / moment / CoP" for n in subsamples) + " |"
    lines = [head, "|---|" + "---|" * len(subsamples)]
    for seed in seeds:
        cells = []
        for n in subsamples:
            w = worst([r for r in rows if r["seed"] == seed], n, key)
            mark = "" if within_aim(w) else " **missed**"
            cells.append(
                f"{100 * w['force_rel']:.2f} % / {100 * w['moment_rel']:.2f} % / {1e3 * w['cop_m']:.2f} mm{mark}"
            )
        lines.append(f"| {seed} | " + " | ".join(cells) + " |")
    summary = []
    for n in subsamples:
        per_bed = [worst([r for r in rows if r["seed"] == s], n, key) for s in seeds]
        w = worst(rows, n, key)
        summary.append(
            f"- {n} x {n}: worst force {100 * w['force_rel']:.2f} %, moment {100 * w['moment_rel']:.2f} %, CoP "
            f"{1e3 * w['cop_m']:.2f} mm; {sum(map(within_aim, per_bed))} of {len(seeds)} beds within 2 % / 1 mm"
        )
    return lines + [""] + summary


def write_results(rows, out_dir, command: str = "") -> tuple:
    """``bed_gravel_convergence.json``, ``.md`` and ``.png`` in ``out_dir`` (atomic writes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cosim.soles import BED_SUBDIVISIONS
    from sole_fem.atomic import save_figure, write_text

    if not rows:
        raise ValueError("no rows: nothing to write")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    seeds = sorted({r["seed"] for r in rows})
    subsamples = sorted({r["n"] for r in rows})
    keys = ["vs_fine"] + (["vs_reference"] if "vs_reference" in rows[0] else [])
    ref_n = rows[0].get("reference_n")
    js = out_dir / "bed_gravel_convergence.json"
    payload = {
        "command": command,
        "default": list(BED_SUBDIVISIONS),
        "aim": AIM,
        "worst": {str(n): {k: worst(rows, n, k) for k in keys} for n in subsamples},
        "rows": rows,
    }
    write_text(js, json.dumps(payload, indent=1) + "\n")
    lines = [
        "# Bed sole on gravel: contact convergence in the terrain sampling",
        "",
        f"Command: `{command}`",
        "",
        "One foot of the bed sole (12 x 7 patches of 18.7 x 18.6 mm, each integrated over its cell "
        "by the midpoint rule) on a 10-20 mm stone bed, lowered until the ground carries F_z0; per bed two "
        "x-y sites, each level, pitched 20 mrad, rolled 20 mrad and shifted by half a patch "
        "(cosim.bed_gravel_convergence). Worst over the bed's 8 poses of force |ΔF| / |F|, moment at the "
        "sole-frame origin |ΔM| / (F_z L/2) and CoP |Δ| (mm); **missed**: outside 2 % / 2 % / 1 mm. "
        f"The default is {BED_SUBDIVISIONS[0]} x {BED_SUBDIVISIONS[1]}; the terrain is the bilinear "
        f"interpolation of the bed's heights on a {1e3 * rows[0]['grid_m']:g} mm grid (cosim.terrain).",
        "",
        "## Against a sampling twice as fine (2n x 2n)",
        "",
        *_table(rows, seeds, subsamples, "vs_fine"),
    ]
    if "vs_reference" in keys:
        lines += [
            "",
            f"## Against a fine reference ({ref_n} x {ref_n})",
            "",
            *_table(rows, seeds, subsamples, "vs_reference"),
        ]
    md = out_dir / "bed_gravel_convergence.md"
    write_text(md, "\n".join(lines) + "\n")

    fig, axes = plt.subplots(len(keys), 2, figsize=(10, 3.2 * len(keys)), squeeze=False)
    for row_ax, key in zip(axes, keys):
        for n in subsamples:
            per_bed = [worst([r for r in rows if r["seed"] == s], n, key) for s in seeds]
            row_ax[0].plot(seeds, [100 * w["force_rel"] for w in per_bed], "o-", label=f"{n} x {n}")
            row_ax[1].plot(seeds, [1e3 * w["cop_m"] for w in per_bed], "o-", label=f"{n} x {n}")
        against = "2n x 2n" if key == "vs_fine" else f"{ref_n} x {ref_n}"
        row_ax[0].axhline(100 * AIM["force_rel"], color="k", ls="--", lw=0.8)
        row_ax[1].axhline(1e3 * AIM["cop_m"], color="k", ls="--", lw=0.8)
        row_ax[0].set_ylabel(f"worst force diff. vs {against} [%]")
        row_ax[1].set_ylabel(f"worst CoP diff. vs {against} [mm]")
        for ax in row_ax:
            ax.set_xlabel("stone bed (seed)")
            ax.grid(alpha=0.3)
        row_ax[0].legend(fontsize=8)
    fig.suptitle("bed sole on gravel at F_z0: sampling convergence (dashed: the aim)")
    fig.tight_layout()
    png = save_figure(fig, out_dir / "bed_gravel_convergence.png", dpi=110)
    return js, md, png


def main(argv=None) -> int:
    import argparse

    from cosim.soles import BED_SUBDIVISIONS

    ap = argparse.ArgumentParser(
        prog="python -m cosim.bed_gravel_convergence",
        description="Convergence of the bed sole's gravel contact in the terrain sampling.",
    )
    ap.add_argument("--seeds", type=nonneg_int("seed"), nargs="+", default=[0, 1, 2, 3, 4], help="stone beds")
    ap.add_argument(
        "--subsamples",
        type=int,
        nargs="+",
        default=[BED_SUBDIVISIONS[0]],
        help=f"sub-points per patch side, each compared with twice as many (default {BED_SUBDIVISIONS[0]})",
    )
    ap.add_argument(
        "--reference", type=int, default=32, help="reference sub-points per patch side (default 32; 0: none)"
    )
    ap.add_argument(
        "--resolution",
        type=float,
        default=None,
        help="the terrain height field's grid in m (default: the walks' own, cosim.terrain.DEFAULT_RESOLUTION)",
    )
    ap.add_argument("--out", default="out/bed_gravel_convergence")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    if min(args.subsamples) < 1:
        ap.error(f"--subsamples needs integers >= 1, got {' '.join(map(str, args.subsamples))}")
    if args.reference < 0:
        ap.error(f"--reference needs an integer >= 1 (or 0: none), got {args.reference}")
    if args.resolution is not None and not (np.isfinite(args.resolution) and 1e-4 <= args.resolution <= 0.01):
        ap.error(f"--resolution needs a grid in [1e-4, 0.01] m, got {args.resolution}")
    output_dir(ap, args.out)  # before any work
    rows = study(
        args.seeds,
        tuple(args.subsamples),
        args.reference or None,
        progress=not args.no_progress,
        resolution=args.resolution,
    )
    cmd = "python -m cosim.bed_gravel_convergence " + " ".join(argv if argv is not None else sys.argv[1:])
    _, md, _ = write_results(rows, args.out, cmd.strip())
    print(Path(md).read_text())
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
