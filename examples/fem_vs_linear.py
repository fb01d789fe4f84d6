"""Your sole's nonlinear FEM against the linear model the controller uses.

Run:   python examples/fem_vs_linear.py [--outline FILE] [--out DIR] [--short]

The controller's sole model is linear: delta = delta0 + J(mu0)^-1 (mu - mu0), with
mu = [F_x, F_y, F_z, x_CoP, y_CoP, Gamma_z] the wrench on the foot and delta the foot's
pose offset. This script loads the same outline as ``own_sole_stiffness.py``, solves the
neo-Hookean foam in unilateral contact with flat ground (``sole_fem.contact``) for

  * the vertical load F_z from 0.5 to 1.5 F_z0 at a centred CoP (compression), and
  * the CoP moved along x at F_z0 (pitch tilt theta_y),

compares each with the linear model, writes ``fem_vs_linear.png`` and
``fem_vs_linear.json``, and checks: the linear model is within 5 % of the FEM in
compression over the load range and within 10 % in tilt for CoPs near the centre, and the
FEM tilts more than the linear model once the CoP is far enough out for the heel to lift.

``--short`` (or SOFTSOLE_EXAMPLE_SHORT=1): a coarse mesh and fewer points.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--outline", default=str(HERE / "data" / "foot_right.svg"))
    ap.add_argument("--units", default="mm")
    ap.add_argument("--out", default="out/examples/fem_vs_linear")
    ap.add_argument("--short", action="store_true", default=os.environ.get("SOFTSOLE_EXAMPLE_SHORT") == "1")
    args = ap.parse_args(argv)

    from sole_fem.contact import SoleContact
    from sole_fem.estimator import LinearEstimator
    from sole_fem.linearize import linearize
    from sole_fem.material import Material
    from sole_fem.outline import read_outline
    from sole_fem.outline_stiffness import compute_outline_stiffness, outline_hex_mesh

    foam, thickness = Material(E=0.5e6, nu=0.3), 0.025
    outline = read_outline(args.outline, units=args.units)
    h, layers = (thickness, 2) if args.short else (thickness / 2, 4)

    # the FEM: one hexahedral mesh of the outline, the contact solver on it
    mesh = outline_hex_mesh(outline, thickness, h, layers)
    fem = SoleContact(mesh, foam, model="neo_hookean")
    # the linear model from the *same* mesh (so the comparison measures the model, not the mesh)
    res = compute_outline_stiffness(
        outline, thickness=thickness, material=foam, element_size=h, layers=layers, jacobian_method="linear_chain_rule"
    )
    lin = linearize(fem, fz0=res.fz0)
    sole = res.sole_model
    sole.J, sole.delta0 = lin.J, lin.delta0  # J(mu0), delta0 of the preloaded contact sole
    linear = LinearEstimator(sole)
    fz0 = sole.fz0

    loads = np.array([0.5, 1.0, 1.5] if args.short else [0.5, 0.75, 1.0, 1.25, 1.5])
    x_front = outline.shell[:, 0].max() - outline.centroid[0]  # toe, from the sole-frame origin
    fracs = np.array([-0.6, -0.15, 0.15, 0.6] if args.short else [-0.6, -0.4, -0.15, 0.15, 0.4, 0.6])
    rows = {"compression": [], "tilt": []}
    for r in loads:
        mu = [0, 0, r * fz0, 0, 0, 0]
        rows["compression"].append((r, -fem.solve(mu=mu).delta[2], -linear(mu)[2]))
    for f in fracs:
        x = f * x_front if f > 0 else f * (outline.centroid[0] - outline.shell[:, 0].min())
        mu = [0, 0, fz0, x, 0, 0]
        state = fem.solve(mu=mu)
        rows["tilt"].append((x, state.delta[4], linear(mu)[4], state.contact_fraction))

    c = np.array(rows["compression"])
    t = np.array(rows["tilt"])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _plot(c, t, fz0, out / "fem_vs_linear.png")
    (out / "fem_vs_linear.json").write_text(
        json.dumps(
            {
                "fz_over_fz0": c[:, 0].tolist(),
                "compression_fem_m": c[:, 1].tolist(),
                "compression_linear_m": c[:, 2].tolist(),
                "x_cop_m": t[:, 0].tolist(),
                "theta_y_fem_rad": t[:, 1].tolist(),
                "theta_y_linear_rad": t[:, 2].tolist(),
                "contact_fraction": t[:, 3].tolist(),
            },
            indent=2,
        )
    )
    for r, a, b in c:
        print(
            f"F_z = {r:4.2f} F_z0: compression FEM {a * 1e3:.4f} mm, linear {b * 1e3:.4f} mm ({100 * (b / a - 1):+.1f} %)"
        )
    for x, a, b, cf in t:
        print(
            f"x_CoP = {x * 1e3:+6.1f} mm: theta_y FEM {a * 1e3:+7.3f} mrad, linear {b * 1e3:+7.3f} mrad, "
            f"{100 * cf:.0f} % of the bottom in contact"
        )

    errors = []
    comp_err = np.abs(c[:, 2] / c[:, 1] - 1)
    if comp_err.max() > 0.05:
        errors.append(f"compression: the linear model is {100 * comp_err.max():.1f} % off (bound 5 %)")
    near = np.abs(fracs) < 0.2
    tilt_err = np.abs(t[near, 2] / t[near, 1] - 1)
    if tilt_err.max() > 0.10:
        errors.append(f"tilt near the centre: the linear model is {100 * tilt_err.max():.1f} % off (bound 10 %)")
    far = np.abs(fracs) >= 0.6
    if not np.all(np.abs(t[far, 1]) > 1.2 * np.abs(t[far, 2])):
        errors.append("far from the centre the FEM should tilt > 1.2x the linear model (part of the sole lifts off)")
    if not np.all(t[far, 3] < 1.0):
        errors.append("far from the centre part of the bottom should have lifted off")
    for e in errors:
        print("CHECK FAILED:", e, file=sys.stderr)
    if not errors:
        print(
            "checks passed: linear within 5 % in compression and 10 % in tilt near the centre; "
            "the FEM tilts more once the sole lifts off"
        )
    print(f"wrote {out / 'fem_vs_linear.png'}")
    return 1 if errors else 0


def _plot(c, t, fz0, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(c[:, 0] * fz0, c[:, 1] * 1e3, "o-", label="nonlinear contact FEM")
    a1.plot(c[:, 0] * fz0, c[:, 2] * 1e3, "s--", label="linear model J(mu0)")
    a1.set_xlabel("F_z (N)")
    a1.set_ylabel("compression (mm)")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8)
    a2.plot(t[:, 0] * 1e3, t[:, 1] * 1e3, "o-", label="nonlinear contact FEM")
    a2.plot(t[:, 0] * 1e3, t[:, 2] * 1e3, "s--", label="linear model J(mu0)")
    a2.set_xlabel("x_CoP (mm, sole frame)")
    a2.set_ylabel("theta_y (mrad)")
    a2.set_title("at F_z0")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
