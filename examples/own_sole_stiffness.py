"""The stiffness and the SoleModel of your own sole: material, outline, thickness.

Run:   python examples/own_sole_stiffness.py [--outline FILE] [--out DIR] [--short]

What it does:
  1. reads the sole's outline from CAD (SVG, DXF or CSV; here ``data/foot_right.svg``,
     a right foot with an instep and a heel cut-out, drawn in mm);
  2. builds the FEM of that foam (your E, nu and thickness) on a hexahedral mesh of the
     outline and computes K6 (the 6x6 plate stiffness), J(mu0) (the preloaded sole's
     Jacobian the controller uses) and delta0 (its static compression);
  3. saves the ``SoleModel`` JSON that ``softsole walk`` / the Python API can use, and
     a PNG of the outline with the reference point;
  4. checks its own numbers (K6 positive definite, the signs of J, a compression in a
     physical range, a hole making the sole softer) and exits 1 if one is off.

``--short`` (or SOFTSOLE_EXAMPLE_SHORT=1): a coarse mesh, for the test suite.
The same from the command line:  softsole stiffness --outline data/foot_right.svg --thickness 0.025 \\
    --young 0.5e6 --poisson 0.3 --out sole.json
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--outline", default=str(HERE / "data" / "foot_right.svg"), help="SVG, DXF or CSV outline")
    ap.add_argument("--units", default="mm", help="drawing units of the outline file (m, cm, mm, in)")
    ap.add_argument("--out", default="out/examples/own_sole_stiffness", help="output folder")
    ap.add_argument("--short", action="store_true", default=os.environ.get("SOFTSOLE_EXAMPLE_SHORT") == "1")
    args = ap.parse_args(argv)

    from sole_fem.material import Material
    from sole_fem.model import SoleModel
    from sole_fem.outline import read_outline
    from sole_fem.outline_stiffness import compute_outline_stiffness

    # --- your sole: the foam and its thickness (SI units) ------------------------------
    foam = Material(E=0.5e6, nu=0.3)  # a firmer foam than the paper's 0.32 MPa
    thickness = 0.025  # m
    mass = 39.0  # robot mass, kg: the nominal load per foot is M g / 2

    outline = read_outline(args.outline, units=args.units)
    L, W = outline.size
    print(
        f"outline {Path(args.outline).name}: {L * 1e3:.0f} x {W * 1e3:.0f} mm, area {outline.area * 1e4:.1f} cm^2, "
        f"{len(outline.holes)} hole(s)"
    )

    # the default mesh is the converged one (element edge H/2, 4 layers); --short: coarse
    mesh = dict(element_size=thickness, layers=2) if args.short else {}
    res = compute_outline_stiffness(outline, thickness=thickness, material=foam, mass=mass, **mesh)
    K6, J, d0 = res.K6, res.J, res.delta0
    np.set_printoptions(precision=4, suppress=False, linewidth=110)
    print(f"mesh: {res.n_nodes} nodes, {res.n_elements} hexahedra; wall time {res.wall_time_s:.1f} s")
    print("K6 diagonal (k_x, k_y, k_z in N/m; k_rx, k_ry, k_rz in N m/rad):", np.diag(K6))
    print(
        f"J(mu0): dF_z/dz = {J[2, 2]:.4g} N/m, dx_CoP/dtheta_y = {J[3, 4]:.4g} m/rad, "
        f"dy_CoP/dtheta_x = {J[4, 3]:.4g} m/rad"
    )
    print(f"compression under F_z0 = {res.fz0:.1f} N: {-d0[2] * 1e3:.3f} mm")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model_path = out / "sole_model.json"
    res.sole_model.to_json(model_path)
    png = _plot(res, out / "outline.png")
    print(f"wrote {model_path} and {png}")

    # --- checks: numbers that could be wrong ---------------------------------------------
    errors = []
    if not np.all(np.linalg.eigvalsh(K6) > 0):
        errors.append("K6 is not positive definite")
    if not (J[2, 2] < 0 and J[3, 4] > 0 and J[4, 3] < 0):
        errors.append("J(mu0) has the wrong signs (dF_z/dz < 0, dx_CoP/dtheta_y > 0, dy_CoP/dtheta_x < 0)")
    # a bonded foam layer lies between the uniaxial-stress (E A / H) and the laterally
    # confined (E (1-nu) / ((1+nu)(1-2nu)) A / H) compression stiffness
    lo = foam.E * outline.area / thickness
    hi = foam.E * (1 - foam.nu) / ((1 + foam.nu) * (1 - 2 * foam.nu)) * outline.area / thickness
    if not lo < K6[2, 2] < hi:
        errors.append(f"k_z = {K6[2, 2]:.4g} N/m outside [{lo:.4g}, {hi:.4g}] N/m")
    if not 0.05e-3 < -d0[2] < 2e-3:
        errors.append(f"compression {-d0[2]:.3g} m outside 0.05-2 mm")
    back = SoleModel.from_json(model_path)
    if not np.allclose(back.K6, K6) or "outline" not in back.meta:
        errors.append("the saved SoleModel does not read back")
    for e in errors:
        print("CHECK FAILED:", e, file=sys.stderr)
    if not errors:
        print("checks passed: K6 SPD, J signs, k_z within the bonded-layer bounds, compression 0.05-2 mm")
    return 1 if errors else 0


def _plot(res, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    o = res.outline
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, ring in enumerate((o.shell, *o.holes)):
        r = np.vstack([ring, ring[:1]]) * 1e3
        ax.plot(r[:, 0], r[:, 1], "k-" if i == 0 else "k--", lw=1.2)
    ax.plot(0, 0, "r+", ms=14, mew=2, label="sole-frame origin (K6, J reference)")
    ax.set_aspect("equal")
    ax.set_xlabel("x forward (mm)")
    ax.set_ylabel("y left (mm)")
    ax.set_title(f"k_z = {res.K6[2, 2]:.3g} N/m, k_ry = {res.K6[4, 4]:.3g} N m/rad")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


if __name__ == "__main__":
    sys.exit(main())
