"""How stiff should the foam be? A sweep of Young's modulus E against the closed loop's
tracking.

Run:   python examples/foam_stiffness_sweep.py [--scenario NAME] [--out DIR] [--short]

For each E the script computes the sole (``sole_fem.stiffness.compute_stiffness``: K6,
J(mu0), delta0 of the paper's 0.224 x 0.13 x 0.02 m sole), and walks a scenario in
closed loop with it (``cosim.loop.run_scenario``): the same SoleModel is the
controller's model and calibrates the simulated ``bed`` sole, so softer foam is both
what the robot stands on and what its admittance control inverts. It writes
``sweep.json`` and ``sweep.png`` (COM and ZMP RMS tracking error and the sole's
compression against E) and checks: every walk succeeds, and the static compression
falls as 1/E (within 5 %), as a linear-elastic sole's must.

``--short`` (or SOFTSOLE_EXAMPLE_SHORT=1): two values of E, a coarse sole mesh, and a
two-step plan instead of the scenario's.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper_gravel", help="a shipped scenario or a .toml path")
    ap.add_argument("--out", default="out/examples/foam_stiffness_sweep")
    ap.add_argument("--short", action="store_true", default=os.environ.get("SOFTSOLE_EXAMPLE_SHORT") == "1")
    args = ap.parse_args(argv)

    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario
    from sole_fem.material import Material
    from sole_fem.stiffness import compute_stiffness

    E_values = [0.16e6, 0.64e6] if args.short else [0.16e6, 0.24e6, 0.32e6, 0.48e6, 0.64e6]
    mesh = (8, 5, 2) if args.short else (22, 13, 4)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sc = load_scenario(args.scenario)
    if args.short:  # a short plan (the scenario's [plan] table takes FootstepPlan.from_steps' arguments)
        sc = sc.with_overrides(
            plan={
                "n_steps": 2,
                "step_length": 0.05,
                "ssp": 0.8,
                "dsp": 1.0,
                "initial_dsp": 1.0,
                "final_dsp": 1.0,
                "initial_hold": 0.5,
                "final_hold": 0.5,
            },
            settle_time=1.0,
        )

    rows = []
    for E in E_values:
        res = compute_stiffness(material=Material(E=E, nu=0.31), mesh=mesh)
        model_path = (out / f"sole_E{E / 1e6:.2f}MPa.json").resolve()
        res.sole_model.to_json(model_path)
        run = run_scenario(
            sc.with_overrides(sole_model=str(model_path)), mode="closed_loop", sole="bed", seed=0, progress=False
        )
        m = run.metrics
        rows.append(
            {
                "E_Pa": E,
                "compression_m": float(-res.delta0[2]),
                "k_z_N_per_m": float(res.K6[2, 2]),
                "success": bool(m.success),
                "com_rms_error_m": m.com_rms_error_m,
                "zmp_rms_error_m": m.zmp_rms_error_m,
                "failure": m.failure,
            }
        )
        print(
            f"E = {E / 1e6:.2f} MPa: compression {1e3 * rows[-1]['compression_m']:.3f} mm, walk "
            f"{'succeeded' if m.success else 'FAILED: ' + m.failure}, COM RMS {100 * m.com_rms_error_m:.2f} cm, "
            f"ZMP RMS {100 * m.zmp_rms_error_m:.2f} cm"
        )
    (out / "sweep.json").write_text(json.dumps({"scenario": sc.name, "mesh": list(mesh), "rows": rows}, indent=2))
    _plot(rows, out / "sweep.png", sc.name)
    print(f"wrote {out / 'sweep.json'} and {out / 'sweep.png'}")

    errors = [f"E = {r['E_Pa'] / 1e6:.2f} MPa: the walk failed ({r['failure']})" for r in rows if not r["success"]]
    E = np.array([r["E_Pa"] for r in rows])
    c = np.array([r["compression_m"] for r in rows])
    ratio = (c * E) / (c[0] * E[0])  # 1 for a compression exactly proportional to 1/E
    if np.max(np.abs(ratio - 1)) > 0.05:
        errors.append(f"the compression does not scale as 1/E: c E relative to the first = {np.round(ratio, 3)}")
    for e in errors:
        print("CHECK FAILED:", e, file=sys.stderr)
    if not errors:
        print("checks passed: every walk succeeded; the compression scales as 1/E within 5 %")
    return 1 if errors else 0


def _plot(rows, path: Path, name: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    E = np.array([r["E_Pa"] for r in rows]) / 1e6
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(E, [100 * r["com_rms_error_m"] for r in rows], "o-", label="COM RMS error")
    a1.plot(E, [100 * r["zmp_rms_error_m"] for r in rows], "s-", label="ZMP RMS error")
    for e, r in zip(E, rows):
        if not r["success"]:
            a1.axvline(e, color="r", alpha=0.3)
    a1.set_xlabel("foam E (MPa)")
    a1.set_ylabel("tracking error (cm)")
    a1.set_title(f"{name}, closed loop")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8)
    a2.loglog(E, [1e3 * r["compression_m"] for r in rows], "o-")
    a2.set_xlabel("foam E (MPa)")
    a2.set_ylabel("compression under F_z0 (mm)")
    a2.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
