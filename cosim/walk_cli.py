"""CLI: ``softsole walk``, ``softsole ablation``, ``softsole demo``.

- ``softsole walk --scenario NAME [--mode MODE] [--sole bed|rigid|ffrf|modal] [--seed N]
  [--out DIR] [--json]`` co-simulates one scenario (a shipped name or a .toml
  path) and writes into DIR (default ``out/walk/<scenario>-<mode>-<sole>``) the
  log of every signal (``log.npz``, ``log.csv``), the paper's Fig. 8 PNGs,
  ``snapshots.png`` and ``summary.json``. ``--json`` prints one JSON object (the
  summary: success, fell, com_rms_error_m, zmp_rms_error_m,
  max_zmp_outside_support_m, sim_time_s, wall_time_s, rtf, status, ...). Exit
  status 0 if the walk succeeded, 1 if it did not, 2 on bad input (refused before
  any physics step, ``--out`` included), 3 if a solver or internal failure stopped
  it, 130 / 143 on SIGINT / SIGTERM (the walk stops after the current tick, writes
  its log and summary up to there and marks the folder interrupted). A folder that
  holds another run is refused unless ``--overwrite`` (which removes that run's
  files first); see ``cosim.run_folder``. ``--terrain-seed N`` replaces the
  scenario's ``[terrain] seed`` (other stones, nothing else); ``--set NAME=VALUE``
  (repeatable) applies a campaign factor (``cosim.campaign.factors``: push,
  payload, stiffness scales, T_p, F/T bias, stone size), so every campaign run can
  be repeated alone.
- ``softsole ablation [--out DIR] [--scenarios ...] [--modes ...] [--soles ...]``
  runs every mode on ``paper_flat`` and ``paper_gravel`` (default) and writes
  ``ablation.md`` and ``ablation.json`` into DIR (default ``out/ablation``). Exit
  status 0 when every run completed (a fall is a result), 3 if a run stopped on a
  solver or internal failure, 130 / 143 when interrupted.
- ``softsole demo [--out DIR]`` runs ``paper_gravel`` in closed loop with the
  ``bed`` sole, writes its figures into DIR (default ``out``), prints where they
  are, the summary, and the sole's stiffness (``SoleModel.default()``). Exit status
  as for ``walk``.
"""

from __future__ import annotations

import contextlib
import json
import sys

from cosim.scenario import MODES
from cosim.scenario import SOLE_KINDS as SOLES
from sole_fem.cli_args import nonneg_int
from walking_control.config import PRESETS

SUMMARY_KEYS = (
    "success",
    "fell",
    "com_rms_error_m",
    "zmp_rms_error_m",
    "max_zmp_outside_support_m",
    "min_zmp_margin_m",
    "final_com_error_m",
    "observer_com_rms_error_m",
    "sim_time_s",
    "wall_time_s",
    "rtf",
)


_seed = nonneg_int("seed")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "walk",
        help="co-simulate one walking scenario",
        description="Co-simulate the walking controller on the Exudyn robot "
        "for one scenario; writes logs, Fig. 8 PNGs, snapshots and summary.json.",
    )
    p.add_argument("--scenario", required=True, help="shipped scenario name (see data/scenarios) or a .toml path")
    p.add_argument("--mode", default="closed_loop", choices=MODES, help="controller mode (default closed_loop)")
    p.add_argument("--sole", default=None, choices=SOLES, help="simulated sole (default: the scenario's)")
    p.add_argument("--seed", type=_seed, default=0, help="sensor-noise seed (default 0)")
    p.add_argument(
        "--terrain-seed",
        type=_seed,
        default=None,
        metavar="N",
        help="gravel packing seed (default: the scenario's [terrain] seed)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        dest="factors",
        help="a perturbation, repeatable: push_impulse (N·s), push_direction (deg), "
        "push_phase (0-1, ssp, dsp), payload (kg), sole_stiffness_scale, tp_scale, "
        "joint_stiffness_scale, ft_bias (N), stone_max (m)",
    )
    p.add_argument("--out", default=None, help="output folder (default out/walk/<scenario>-<mode>-<sole>)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _overwrite_option(p)
    _controller_option(p)
    p.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="KIND:T:DURATION[:TARGET[:MAG]]",
        help="inject a sensor fault into what the controller reads (repeatable): "
        "ft_dropout:T:D:right|left, imu_glitch:T:D::RAD, encoder_stuck:T:D:JOINT "
        "(D = inf: to the end); see cosim.faults",
    )
    p.add_argument(
        "--ffrf-patches",
        type=int,
        nargs=2,
        default=None,
        metavar=("PX", "PY"),
        help="with --sole ffrf or modal: contact patches along x, y (default 12 7; coarser, "
        "e.g. 8 5, on flat ground only: ~3x faster, within 5 %% of the FEM)",
    )
    p.add_argument(
        "--vtk-every",
        type=int,
        default=0,
        metavar="N",
        help="with --sole ffrf or modal: write the deformed soles to <out>/vtk every N ticks "
        "(5 ms each; soles.pvd plays them in ParaView)",
    )
    p.set_defaults(func=cmd_walk)

    p = subparsers.add_parser(
        "ablation",
        help="all controller modes on flat ground and gravel",
        description="Run the controller modes on the paper's scenarios and write "
        "ablation.md and ablation.json (one row per run).",
    )
    p.add_argument("--out", default="out/ablation", help="output folder (default out/ablation)")
    p.add_argument("--scenarios", nargs="+", default=["paper_flat", "paper_gravel"], help="scenario names")
    p.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES, help="controller modes")
    p.add_argument("--soles", nargs="+", default=["bed"], choices=SOLES, help="simulated soles (default bed)")
    p.add_argument(
        "--ffrf-patches",
        type=int,
        nargs=2,
        default=None,
        metavar=("PX", "PY"),
        help="the flexible soles' contact patches (default 12 7; coarser on flat ground only)",
    )
    p.add_argument("--seed", type=_seed, default=0, help="sensor-noise seed (default 0)")
    p.add_argument(
        "--controllers",
        nargs="+",
        default=["default", "paper"],
        choices=list(PRESETS),
        help="controller presets to compare (default: both)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the per-run PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _overwrite_option(p)
    p.set_defaults(func=cmd_ablation)

    p = subparsers.add_parser(
        "demo",
        help="the paper's gravel walk, closed loop, bed sole",
        description="Run paper_gravel in closed loop with the bed sole, write its "
        "figures, print the summary and the sole's stiffness.",
    )
    p.add_argument("--out", default="out", help="output folder (default out)")
    p.add_argument("--seed", type=_seed, default=0, help="sensor-noise seed (default 0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _overwrite_option(p)
    p.set_defaults(func=cmd_demo)


def _controller_option(p) -> None:
    p.add_argument(
        "--controller",
        default="default",
        metavar="NAME|FILE",
        help="controller preset: default (leg odometry, online pattern, robust admittance) "
        "or paper (Pajon et al. 2017 exactly), or a TOML configuration file "
        "(walking_control.config); default %(default)s",
    )


def _overwrite_option(p) -> None:
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a run already in the output folder (its files are removed first)",
    )


def walk_exit_status(result, stop=None) -> int:
    """Exit status of a walk (see ``cosim.cli``): 0 succeeded, 1 failed its success
    criterion, 3 stopped by a solver or internal failure, 128 + signal if interrupted."""
    if result.status == "interrupted":
        return stop.exit_status if stop is not None and stop.exit_status else 130
    if result.status == "error":
        return 3
    return 0 if result.metrics.success else 1


def _report_error(command: str, result, debug: bool) -> None:
    if result.status != "error":
        return
    import traceback

    where = (
        f" (the log up to t = {result.metrics.sim_time_s:.3f} s is in {result.out_dir}/)"
        if result.out_dir is not None
        else ""
    )
    print(
        f"softsole {command}: solver failed: {result.error}{where}" + ("" if debug else " (--debug for the traceback)"),
        file=sys.stderr,
    )
    if debug and result.exception is not None:
        traceback.print_exception(type(result.exception), result.exception, result.exception.__traceback__)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def print_summary(summary: dict, out=None) -> None:
    """Human-readable summary lines (to ``out``, default: the current ``sys.stdout``)."""
    out = sys.stdout if out is None else out
    verdict = "SUCCESS" if summary.get("success") else "FAILED"
    seeds = f"seed {summary['seed']}"
    if summary.get("terrain_seed") is not None:
        seeds += f" | terrain seed {summary['terrain_seed']}"
    print(f"{summary['scenario']} | mode {summary['mode']} | sole {summary['sole']} | {seeds}: {verdict}", file=out)
    if summary.get("perturbation"):
        print("  perturbation: " + ", ".join(f"{k} = {v}" for k, v in summary["perturbation"].items()), file=out)
    if summary.get("failure"):
        print(f"  why: {summary['failure']}", file=out)
    for k in SUMMARY_KEYS[1:]:
        if k in summary:
            print(f"  {k:28s} {_fmt(summary[k])}", file=out)


def walk_perturbation(settings: list):
    """The ``Perturbation`` of ``softsole walk --set NAME=VALUE ...``."""
    from cosim.campaign.factors import parse_set
    from cosim.perturbation import Perturbation

    values = {}
    for text in settings:
        name, value = parse_set(text)
        if name in ("noise_seed", "terrain_seed"):
            flag = "--seed" if name == "noise_seed" else "--terrain-seed"
            raise ValueError(f"--set {name}: give the seed with {flag}")
        if name in values:
            raise ValueError(f"--set {name} is given twice")
        values[name] = value
    return Perturbation.from_dict(values)


def cmd_walk(args) -> int:
    from cosim.faults import parse_fault
    from cosim.loop import run_scenario
    from cosim.run_folder import RunFolder, StopSignals
    from cosim.scenario import load_scenario
    from walking_control.config import controller_preset

    sc = load_scenario(args.scenario)
    perturbation = walk_perturbation(args.factors)
    sole = args.sole or sc.sole
    controller_preset(args.controller)  # a bad name or file: refused before any work
    faults = [parse_fault(f) for f in args.fault]
    out = args.out if args.out is not None else f"out/walk/{sc.name}-{args.mode}-{sole}"
    RunFolder.check(out, overwrite=args.overwrite)
    # With --json, stdout carries exactly one JSON object: anything the libraries
    # print while running (e.g. Exudyn's import banner) goes to stderr.
    with StopSignals() as stop, contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext():
        res = run_scenario(
            sc,
            mode=args.mode,
            sole=sole,
            seed=args.seed,
            out_dir=out,
            progress=not args.no_progress,
            plots=not args.no_plots,
            vtk_every=args.vtk_every,
            ffrf_patches=args.ffrf_patches,
            overwrite=args.overwrite,
            stop=stop,
            terrain_seed=args.terrain_seed,
            perturbation=perturbation,
            controller=args.controller,
            faults=faults,
        )
    summary = res.summary()
    if args.json:
        from cosim.logs import _clean_json

        print(json.dumps(_clean_json(summary), default=str))
    else:
        print_summary(summary)
        print(f"  files in {out}/ (status {res.status})")
    _report_error("walk", res, getattr(args, "debug", False))
    return walk_exit_status(res, stop)


def cmd_ablation(args) -> int:
    from cosim.ablation import run_ablation
    from cosim.run_folder import RunFolder, StopSignals

    def echo(row):
        verdict = "success" if row["success"] else "failed"
        paper = {True: "walks", False: "fails", None: "not reported"}[row["paper_success"]]
        print(
            f"{row['scenario']:14s} {row['mode']:12s} {row['sole']:6s} {row['controller']:8s} {verdict:8s} "
            f"(paper: {paper}) "
            f"RTF {_fmt(row['rtf'])}  {row.get('failure') or ''}",
            flush=True,
        )

    RunFolder.check(args.out, overwrite=args.overwrite)
    with StopSignals() as stop:
        rows = run_ablation(
            args.out,
            scenarios=args.scenarios,
            modes=args.modes,
            soles=args.soles,
            seed=args.seed,
            progress=not args.no_progress,
            plots=not args.no_plots,
            echo=echo,
            ffrf_patches=args.ffrf_patches,
            overwrite=args.overwrite,
            stop=stop,
            controllers=args.controllers,
        )
    print(f"wrote {args.out}/ablation.md and {args.out}/ablation.json")
    from cosim.run_folder import read_manifest

    manifest = read_manifest(args.out)
    if manifest is not None and manifest["status"] == "interrupted":
        print(
            f"softsole ablation: interrupted after {len(rows)} run(s); {args.out} is marked interrupted",
            file=sys.stderr,
        )
        return stop.exit_status or 130
    errors = [r for r in rows if r.get("error")]
    for r in errors:
        print(
            f"softsole ablation: solver failed in {r['scenario']} {r['mode']} {r['sole']}: {r['error']}",
            file=sys.stderr,
        )
    return 3 if errors else 0


def sole_stiffness_lines(sole_model) -> list[str]:
    """A few lines describing a SoleModel's stiffness (K6 diagonal, J, F_z0, δ0)."""
    import numpy as np

    K = np.asarray(sole_model.K6, float)
    names = ("x", "y", "z", "rx", "ry", "rz")
    units = ("N/m",) * 3 + ("N·m/rad",) * 3
    lines = [
        f"sole {sole_model.length:.3f} × {sole_model.width:.3f} × {sole_model.thickness:.3f} m, "
        f"F_z0 = {sole_model.fz0:.1f} N"
    ]
    lines.append("  K6 diagonal (wrench on the top plate per unit displacement, at the top-face centre):")
    lines += [f"    k_{n:2s} = {K[i, i]:.4g} {u}" for i, (n, u) in enumerate(zip(names, units))]
    J = np.asarray(sole_model.J, float)
    J = np.where(np.abs(J) < 1e-9 * np.abs(J).max(axis=1, keepdims=True), 0.0, J)  # round-off → 0
    with np.printoptions(precision=4, suppress=False, linewidth=120):
        lines.append("  J(μ0) = ∂[F_x F_y F_z x_CoP y_CoP Γ_z]/∂[p_x p_y p_z θ_x θ_y θ_z]:")
        lines += ["    " + row for row in str(J).splitlines()]
    d0 = np.asarray(sole_model.delta0, float)
    lines.append(
        f"  δ0 (nominal deformation under F_z0) = {np.array2string(d0, precision=4)}  (δ0_z = {1000 * d0[2]:.2f} mm)"
    )
    return lines


def cmd_demo(args) -> int:
    from cosim.loop import run_scenario
    from cosim.run_folder import RunFolder, StopSignals
    from sole_fem.model import SoleModel

    RunFolder.check(args.out, overwrite=args.overwrite)
    print("softsole demo: paper_gravel, closed loop, bed sole (Pajon et al. 2017, Fig. 8)", flush=True)
    for line in sole_stiffness_lines(SoleModel.default()):
        print(line)
    with StopSignals() as stop:
        res = run_scenario(
            "paper_gravel",
            mode="closed_loop",
            sole="bed",
            seed=args.seed,
            out_dir=args.out,
            progress=not args.no_progress,
            plots=True,
            overwrite=args.overwrite,
            stop=stop,
        )
    print_summary(res.summary())
    print(f"figures and logs in {args.out}/ (status {res.status}):")
    for p in res.files:
        print(f"  {p}")
    _report_error("demo", res, getattr(args, "debug", False))
    return walk_exit_status(res, stop)
