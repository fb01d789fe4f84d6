"""The mode-convergence study of the flexible sole: static compression and tilt of
the reduced sole against the full linear FEM, per patch grid and number of HCB
modes; CSV + PNG output and its command line (``python -m cosim.ffrf_sole``)."""

from __future__ import annotations

import os
import sys

import numpy as np

from cosim.ffrf_sole.config import GRAVITY, FFRFSoleConfig
from cosim.ffrf_sole.modes import build_modes, reduced_plate_stiffness


def mode_convergence(
    cfg: FFRFSoleConfig | None = None,
    grids=((2, 2), (4, 3), (6, 4), (8, 5), (12, 7)),
    n_eigs=(0, 6),
    load: float | None = None,
) -> list[dict]:
    """Convergence of the reduced sole's static compression and tilt under the standing
    load with the number of modes, against the full linear FEM with a bonded bottom.

    For each patch grid and number of HCB modes: the compression δ_z = F_z/K_zz under
    ``load`` (default F_z0 = 39 kg · g / 2) and the roll / pitch tilt under a moment
    that moves the CoP by 2 cm (M = 0.02 m · F_z), and their ratio to the full FEM.
    Grids coarser than ``cfg.max_pitch`` are allowed here (study only).
    """
    from sole_fem.linear import assemble, condense_plate
    from sole_fem.mesh import box_mesh

    cfg = cfg or FFRFSoleConfig()
    load = 39.0 * GRAVITY / 2 if load is None else float(load)
    mesh = box_mesh(cfg.length, cfg.width, cfg.thickness, *cfg.mesh)
    K6 = condense_plate(assemble(mesh, cfg.material, with_mass=False)).K6
    # the foot pushes down with F_z at the CoP (0.02, 0.02) m: moment (−y F, x F, 0)
    wrench = np.array([0.0, 0.0, -load, -0.02 * load, 0.02 * load, 0.0])
    full = np.linalg.solve(K6, wrench)
    rows = []
    for grid in grids:
        for ne in n_eigs:
            m = build_modes(cfg, patches=grid, n_eig=ne)
            K6r = reduced_plate_stiffness(m, cfg)
            red = np.linalg.solve(K6r, wrench)
            rows.append(
                {
                    "patches": tuple(grid),
                    "n_eig": int(ne),
                    "n_modes": m.n_modes,
                    "compression_m": float(-red[2]),
                    "tilt_x_rad": float(red[3]),
                    "tilt_y_rad": float(red[4]),
                    "compression_ratio": float(red[2] / full[2]),
                    "tilt_x_ratio": float(red[3] / full[3]),
                    "tilt_y_ratio": float(red[4] / full[4]),
                    "full_compression_m": float(-full[2]),
                }
            )
    return rows


def write_convergence(rows: list[dict], out_dir) -> tuple[str, str]:
    """Write the :func:`mode_convergence` table as CSV and a PNG plot into ``out_dir``
    (atomically). Returns (csv path, png path)."""
    import csv
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure, write_text

    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    keys = [
        "patches",
        "n_eig",
        "n_modes",
        "compression_m",
        "tilt_x_rad",
        "tilt_y_rad",
        "compression_ratio",
        "tilt_x_ratio",
        "tilt_y_ratio",
        "full_compression_m",
    ]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(keys)
    for r in rows:
        w.writerow(["x".join(map(str, r["patches"])) if k == "patches" else r[k] for k in keys])
    csv_path = os.path.join(out_dir, "ffrf_mode_convergence.csv")
    write_text(csv_path, buf.getvalue())

    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    for ne in sorted({r["n_eig"] for r in rows}):
        sel = sorted((r for r in rows if r["n_eig"] == ne), key=lambda r: r["n_modes"])
        n = [r["n_modes"] for r in sel]
        for key, mk, lab in (
            ("compression_ratio", "o", "compression"),
            ("tilt_x_ratio", "s", "roll tilt"),
            ("tilt_y_ratio", "^", "pitch tilt"),
        ):
            ax.plot(n, [r[key] for r in sel], marker=mk, ls="-" if ne else "--", label=f"{lab}, {ne} HCB modes")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axhspan(0.9, 1.1, color="0.9", zorder=0)
    ax.set_xlabel("number of modes (3 in-plane + patch + HCB)")
    ax.set_ylabel("reduced / full linear FEM (bonded)")
    ax.set_title("FFRF sole: static response under F_z0 with a 2 cm CoP offset")
    ax.legend(fontsize=7)
    fig.tight_layout()
    png_path = os.path.join(out_dir, "ffrf_mode_convergence.png")
    save_figure(fig, png_path, dpi=120)
    return csv_path, png_path


def main(argv=None) -> int:
    """``python -m cosim.ffrf_sole [--out DIR]``: the mode-convergence study."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m cosim.ffrf_sole",
        description="Mode convergence of the FFRF sole (static compression and tilt vs the full FEM).",
    )
    parser.add_argument("--out", default="results/ffrf", help="output folder (default: %(default)s)")
    args = parser.parse_args(argv)
    rows = mode_convergence(FFRFSoleConfig(max_pitch=1.0))
    for r in rows:
        print(
            f"{'x'.join(map(str, r['patches'])):>5} HCB {r['n_eig']:2d} modes {r['n_modes']:3d}: "
            f"compression {r['compression_m'] * 1e3:.4f} mm (x{r['compression_ratio']:.4f}), "
            f"roll x{r['tilt_x_ratio']:.4f}, pitch x{r['tilt_y_ratio']:.4f}"
        )
    csv_path, png_path = write_convergence(rows, args.out)
    print(f"wrote {csv_path} and {png_path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
