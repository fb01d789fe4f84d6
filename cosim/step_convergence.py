"""The contact the controller samples, as a function of the physics step: the walk that
the time-step convergence test (``tests/test_step_convergence.py``) and its benchmark
(``benchmarks/bench_simulation.py``) both run, and the whole-walk study behind
``data/results/step_convergence/``.

``python -m cosim.step_convergence --out DIR [--scenario paper_flat paper_gravel]
[--steps 1e-3 5e-4 2.5e-4] [--seconds S]`` runs each scenario (closed loop, bed sole,
noise-free sensors) at each physics step for its whole plan (or ``S`` seconds) and
writes ``step_convergence.json``, ``.md`` and one ``.png`` per scenario (atomically):
per foot, the RMS difference of F_z at the controller's 5 ms ticks from the finest
step over the foot's mean load there, its largest difference, and the RMS CoP
difference where both carry at least F_z0/4.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

#: A foot carries load, for the CoP comparison, from a quarter of the nominal F_z0 (N).
LOADED_N = 191.3 / 4

#: The controller's period, s: the contact is sampled at its ticks.
TICK = 0.005


def walk_contacts(h: float, seconds: float | None, scenario: str = "paper_flat") -> tuple[np.ndarray, float]:
    """``scenario`` (default ``paper_flat``) in closed loop on the bed sole with
    noise-free sensors at physics step ``h`` [s], for ``seconds`` (None: the plan's
    duration): per 5 ms tick, each foot's contact F_z [N] and CoP
    (x, y) [m] (columns right F_z, x, y, left F_z, x, y; the CoP NaN below 1 N) from the
    ground-truth contact wrench in the sole frame (without the foot's own weight and
    inertia); and the wall time of the loop [s]."""
    from cosim.scenario import load_scenario
    from cosim.simulation import Simulation
    from walking_control.controller import Controller
    from walking_control.robot_model import half_sitting_joints

    sc = load_scenario(scenario)
    sim = Simulation(
        sole="bed",
        terrain=sc.build_terrain(),
        sole_model=sc.build_sole_model(),
        noise=None,
        servo_gains=sc.build_servo_gains(),
        step_size=h,
    )
    ctrl = Controller(sc.build_plan(), sc.build_sole_model(), "closed_loop", None)
    sim.reset(half_sitting_joints())
    if seconds is None:
        seconds = ctrl.duration
    rows = []
    w0 = time.perf_counter()
    try:
        for _ in range(int(round(seconds / TICK))):
            s = sim.read_sensors()
            gt = sim.ground_truth()
            row = []
            for foot in ("right", "left"):
                W, p = gt[foot]["wrench"], gt[foot]["sole_pos"]
                fz = W[2]
                row += [fz, p[0] - W[4] / fz if fz > 1 else np.nan, p[1] + W[3] / fz if fz > 1 else np.nan]
            rows.append(row)
            sim.advance(np.asarray(ctrl.step(s, s.t), float), TICK)
    finally:
        sim.close()
    return np.array(rows), time.perf_counter() - w0


def compare(runs: dict, ref_h: float) -> list[dict]:
    """Per step h != ref_h and per foot: the F_z and CoP differences of ``runs[h]``
    (``walk_contacts`` arrays) from ``runs[ref_h]`` (module docstring)."""
    ref = runs[ref_h]
    out = []
    for h, a in sorted(runs.items(), reverse=True):
        if h == ref_h:
            continue
        for k, foot in enumerate(("right", "left")):
            fz, fr = a[:, 3 * k], ref[:, 3 * k]
            loaded = (fr > LOADED_N) & (fz > LOADED_N)
            dc = np.hypot(*(a[loaded, 3 * k + 1 : 3 * k + 3] - ref[loaded, 3 * k + 1 : 3 * k + 3]).T)
            out.append(
                {
                    "h_s": h,
                    "foot": foot,
                    "mean_load_N": float(fr.mean()),
                    "fz_rms_over_mean_load": float(np.sqrt(np.mean((fz - fr) ** 2)) / fr.mean()),
                    "fz_max_diff_N": float(np.abs(fz - fr).max()),
                    "cop_rms_mm": float(1e3 * np.sqrt(np.mean(dc**2))) if loaded.any() else float("nan"),
                    "loaded_ticks": int(loaded.sum()),
                }
            )
    return out


def plot(scenario: str, runs: dict, path) -> Path:
    """Right and left F_z at the ticks for every step, and each step's difference from
    the finest."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure

    ref_h = min(runs)
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    for k, foot in enumerate(("right", "left")):
        for h, a in sorted(runs.items(), reverse=True):
            t = TICK * np.arange(len(a))
            axes[0, k].plot(t, a[:, 3 * k], lw=0.8, label=f"h = {1e3 * h:g} ms")
            if h != ref_h:
                axes[1, k].plot(t, a[:, 3 * k] - runs[ref_h][:, 3 * k], lw=0.8, label=f"h = {1e3 * h:g} ms")
        axes[0, k].set_title(f"{scenario}: {foot} foot")
        axes[0, k].set_ylabel("F_z at the 5 ms ticks (N)")
        axes[1, k].set_ylabel(f"F_z - F_z(h = {1e3 * ref_h:g} ms) (N)")
        axes[1, k].set_xlabel("t (s)")
        axes[0, k].legend(fontsize=8)
        axes[1, k].legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path, dpi=100)


def markdown(result: dict) -> str:
    lines = [
        "# Contact force against the physics step, over whole walks",
        "",
        f"Made by `{result['command']}`.",
        "",
        "Closed loop, bed sole, noise-free sensors (`cosim.step_convergence.walk_contacts`); each "
        "foot's ground-truth contact F_z and CoP sampled at the controller's 5 ms ticks, compared "
        f"with the finest step (h = {1e3 * result['reference_h_s']:g} ms): RMS F_z difference over "
        "the foot's mean load, largest F_z difference, RMS CoP difference where both runs put at "
        f"least {LOADED_N:.1f} N on the foot.",
        "",
        "| scenario | h (ms) | foot | mean load (N) | F_z RMS diff | F_z max diff (N) | CoP RMS diff (mm) | wall (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sc in result["scenarios"]:
        for r in sc["rows"]:
            lines.append(
                f"| {sc['scenario']} | {1e3 * r['h_s']:g} | {r['foot']} | {r['mean_load_N']:.1f} | "
                f"{100 * r['fz_rms_over_mean_load']:.2f} % | {r['fz_max_diff_N']:.1f} | {r['cop_rms_mm']:.2f} | "
                f"{sc['wall_s'][str(r['h_s'])]:.0f} |"
            )
    worst = max(r["fz_rms_over_mean_load"] for sc in result["scenarios"] for r in sc["rows"] if r["h_s"] == 1e-3)
    lines += ["", f"Worst F_z RMS difference at the default h = 1 ms: {100 * worst:.2f} % of the mean load.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    import argparse

    from sole_fem.atomic import write_text

    ap = argparse.ArgumentParser(
        prog="python -m cosim.step_convergence",
        description="The contact the controller samples against the physics step, over whole walks.",
    )
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--scenario", nargs="+", default=["paper_flat", "paper_gravel"], help="shipped scenarios")
    ap.add_argument("--steps", type=float, nargs="+", default=[1e-3, 5e-4, 2.5e-4], help="physics steps (s)")
    ap.add_argument("--seconds", type=float, default=None, help="simulated time (default: each whole plan)")
    args = ap.parse_args(argv)
    if len(args.steps) < 2 or min(args.steps) <= 0 or max(args.steps) > TICK or len(set(args.steps)) < len(args.steps):
        ap.error(f"--steps must be >= 2 distinct physics steps in (0, {TICK}] s, got {args.steps}")
    if 1e-3 not in args.steps:
        ap.error("--steps must include the default 1e-3 s")
    if args.seconds is not None and not args.seconds > 0:
        ap.error(f"--seconds must be > 0, got {args.seconds}")
    from cosim.scenario import load_scenario

    for name in args.scenario:
        try:
            load_scenario(name)
        except ValueError as exc:
            ap.error(str(exc))
    from sole_fem.cli_args import output_dir

    out = output_dir(ap, args.out)  # before any walk
    cmd = "python -m cosim.step_convergence " + " ".join(argv if argv is not None else sys.argv[1:])
    result: dict = {"command": cmd.strip(), "reference_h_s": min(args.steps), "scenarios": []}
    for name in args.scenario:
        runs, walls = {}, {}
        for h in sorted(args.steps, reverse=True):
            runs[h], walls[str(h)] = walk_contacts(h, args.seconds, name)
            print(
                f"{name}: h = {1e3 * h:g} ms, {len(runs[h]) * TICK:.1f} s simulated in {walls[str(h)]:.0f} s",
                flush=True,
            )
        result["scenarios"].append(
            {
                "scenario": name,
                "seconds": len(runs[min(runs)]) * TICK,
                "rows": compare(runs, min(runs)),
                "wall_s": walls,
            }
        )
        plot(name, runs, out / f"step_convergence_{name}.png")
        write_text(out / "step_convergence.json", json.dumps(result, indent=1) + "\n")
        write_text(out / "step_convergence.md", markdown(result))
    print(markdown(result))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
