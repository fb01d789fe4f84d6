"""CLI: ``softsole walk``, ``softsole ablation``, ``softsole demo``.

- ``softsole walk --scenario NAME [--mode MODE] [--sole bed|rigid|ffrf|modal] [--seed N]
  [--out DIR] [--json]`` co-simulates one scenario (a shipped name or a .toml
  path) and writes into DIR (default ``out/walk/<scenario>-<mode>-<sole>``) the
  log of every signal (``log.npz``, ``log.csv``), the paper's Fig. 8 PNGs,
  ``snapshots.png`` and ``summary.json``. ``--json`` prints one JSON object (the
  summary: success, fell, com_rms_error_m, zmp_rms_error_m,
  max_zmp_outside_support_m, sim_time_s, wall_time_s, rtf, ...). Exit status 0
  if the walk succeeded, 1 if it did not, 2 on bad input.
- ``softsole ablation [--out DIR] [--scenarios ...] [--modes ...] [--soles ...]``
  runs every mode on ``paper_flat`` and ``paper_gravel`` (default) and writes
  ``ablation.md`` and ``ablation.json`` into DIR (default ``out/ablation``).
- ``softsole demo [--out DIR]`` runs ``paper_gravel`` in closed loop with the
  ``bed`` sole, writes its figures into DIR (default ``out``), prints where they
  are, the summary, and the sole's stiffness (``SoleModel.default()``).
"""
from __future__ import annotations

import contextlib
import json
import sys

from cosim.scenario import MODES
from cosim.scenario import SOLE_KINDS as SOLES

SUMMARY_KEYS = ("success", "fell", "com_rms_error_m", "zmp_rms_error_m",
                "max_zmp_outside_support_m", "min_zmp_margin_m", "final_com_error_m", "observer_com_rms_error_m",
                "sim_time_s", "wall_time_s", "rtf")


def _seed(text: str) -> int:
    import argparse

    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed must be an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"seed must be an integer >= 0, got {v}")
    return v


def register(subparsers) -> None:
    p = subparsers.add_parser("walk", help="co-simulate one walking scenario",
                              description="Co-simulate the walking controller on the Exudyn robot "
                              "for one scenario; writes logs, Fig. 8 PNGs, snapshots and summary.json.")
    p.add_argument("--scenario", required=True, help="shipped scenario name (see data/scenarios) or a .toml path")
    p.add_argument("--mode", default="closed_loop", choices=MODES, help="controller mode (default closed_loop)")
    p.add_argument("--sole", default=None, choices=SOLES, help="simulated sole (default: the scenario's)")
    p.add_argument("--seed", type=_seed, default=0, help="sensor-noise seed (default 0)")
    p.add_argument("--out", default=None, help="output folder (default out/walk/<scenario>-<mode>-<sole>)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--ffrf-patches", type=int, nargs=2, default=None, metavar=("PX", "PY"),
                   help="with --sole ffrf or modal: contact patches along x, y (default 12 7; coarser, "
                        "e.g. 8 5, on flat ground only: ~3x faster, within 5 %% of the FEM)")
    p.add_argument("--vtk-every", type=int, default=0, metavar="N",
                   help="with --sole ffrf or modal: write the deformed soles to <out>/vtk every N ticks "
                        "(5 ms each; soles.pvd plays them in ParaView)")
    p.set_defaults(func=cmd_walk)

    p = subparsers.add_parser("ablation", help="all controller modes on flat ground and gravel",
                              description="Run the controller modes on the paper's scenarios and write "
                              "ablation.md and ablation.json (one row per run).")
    p.add_argument("--out", default="out/ablation", help="output folder (default out/ablation)")
    p.add_argument("--scenarios", nargs="+", default=["paper_flat", "paper_gravel"], help="scenario names")
    p.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES, help="controller modes")
    p.add_argument("--soles", nargs="+", default=["bed"], choices=SOLES, help="simulated soles (default bed)")
    p.add_argument("--ffrf-patches", type=int, nargs=2, default=None, metavar=("PX", "PY"),
                   help="the flexible soles' contact patches (default 12 7; coarser on flat ground only)")
    p.add_argument("--seed", type=_seed, default=0, help="sensor-noise seed (default 0)")
    p.add_argument("--no-plots", action="store_true", help="skip the per-run PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_ablation)

    p = subparsers.add_parser("demo", help="the paper's gravel walk, closed loop, bed sole",
                              description="Run paper_gravel in closed loop with the bed sole, write its "
                              "figures, print the summary and the sole's stiffness.")
    p.add_argument("--out", default="out", help="output folder (default out)")
    p.add_argument("--seed", type=_seed, default=0, help="sensor-noise seed (default 0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_demo)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def print_summary(summary: dict, out=sys.stdout) -> None:
    """Human-readable summary lines."""
    verdict = "SUCCESS" if summary.get("success") else "FAILED"
    print(f"{summary['scenario']} | mode {summary['mode']} | sole {summary['sole']} | seed "
          f"{summary['seed']}: {verdict}", file=out)
    if summary.get("failure"):
        print(f"  why: {summary['failure']}", file=out)
    for k in SUMMARY_KEYS[1:]:
        if k in summary:
            print(f"  {k:28s} {_fmt(summary[k])}", file=out)


def cmd_walk(args) -> int:
    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    sc = load_scenario(args.scenario)
    sole = args.sole or sc.sole
    out = args.out or f"out/walk/{sc.name}-{args.mode}-{sole}"
    # With --json, stdout carries exactly one JSON object: anything the libraries
    # print while running (e.g. Exudyn's import banner) goes to stderr.
    with contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext():
        res = run_scenario(sc, mode=args.mode, sole=sole, seed=args.seed, out_dir=out,
                           progress=not args.no_progress, plots=not args.no_plots,
                           vtk_every=args.vtk_every, ffrf_patches=args.ffrf_patches)
    summary = res.summary()
    if args.json:
        from cosim.logs import _clean_json

        print(json.dumps(_clean_json(summary), default=str))
    else:
        print_summary(summary)
        print(f"  files in {out}/")
    return 0 if summary["success"] else 1


def cmd_ablation(args) -> int:
    from cosim.ablation import run_ablation

    def echo(row):
        verdict = "success" if row["success"] else "failed"
        paper = {True: "walks", False: "fails", None: "not reported"}[row["paper_success"]]
        print(f"{row['scenario']:14s} {row['mode']:12s} {row['sole']:6s} {verdict:8s} (paper: {paper}) "
              f"RTF {_fmt(row['rtf'])}  {row.get('failure') or ''}", flush=True)

    run_ablation(args.out, scenarios=args.scenarios, modes=args.modes, soles=args.soles, seed=args.seed,
                 progress=not args.no_progress, plots=not args.no_plots, echo=echo,
                 ffrf_patches=args.ffrf_patches)
    print(f"wrote {args.out}/ablation.md and {args.out}/ablation.json")
    return 0


def sole_stiffness_lines(sole_model) -> list[str]:
    """A few lines describing a SoleModel's stiffness (K6 diagonal, J, F_z0, δ0)."""
    import numpy as np

    K = np.asarray(sole_model.K6, float)
    names = ("x", "y", "z", "rx", "ry", "rz")
    units = ("N/m",) * 3 + ("N·m/rad",) * 3
    lines = [f"sole {sole_model.length:.3f} × {sole_model.width:.3f} × {sole_model.thickness:.3f} m, "
             f"F_z0 = {sole_model.fz0:.1f} N"]
    lines.append("  K6 diagonal (wrench on the top plate per unit displacement, at the top-face centre):")
    lines += [f"    k_{n:2s} = {K[i, i]:.4g} {u}" for i, (n, u) in enumerate(zip(names, units))]
    J = np.asarray(sole_model.J, float)
    J = np.where(np.abs(J) < 1e-9 * np.abs(J).max(axis=1, keepdims=True), 0.0, J)  # round-off → 0
    with np.printoptions(precision=4, suppress=False, linewidth=120):
        lines.append("  J(μ0) = ∂[F_x F_y F_z x_CoP y_CoP Γ_z]/∂[p_x p_y p_z θ_x θ_y θ_z]:")
        lines += ["    " + row for row in str(J).splitlines()]
    d0 = np.asarray(sole_model.delta0, float)
    lines.append(f"  δ0 (nominal deformation under F_z0) = {np.array2string(d0, precision=4)}"
                 f"  (δ0_z = {1000 * d0[2]:.2f} mm)")
    return lines


def cmd_demo(args) -> int:
    from cosim.loop import run_scenario
    from sole_fem.model import SoleModel

    print("softsole demo: paper_gravel, closed loop, bed sole (Pajon et al. 2017, Fig. 8)", flush=True)
    for line in sole_stiffness_lines(SoleModel.default()):
        print(line)
    res = run_scenario("paper_gravel", mode="closed_loop", sole="bed", seed=args.seed, out_dir=args.out,
                       progress=not args.no_progress, plots=True)
    print_summary(res.summary())
    print(f"figures and logs in {args.out}/:")
    for p in res.files:
        print(f"  {p}")
    return 0
