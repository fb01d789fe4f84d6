"""Cross-validation of two simulated soles along the same walk (``softsole compare-soles``).

Runs one scenario with two soles (default ``ffrf`` — the FEM foam as an Exudyn FFRF
body — against ``bed``, the calibrated grid of contacts) under the same controller,
seed and plan, or reads two finished runs (``--runs DIR_A DIR_B``, each with the
``log.npz`` that ``softsole walk`` writes), and compares the ground-truth contact of
each foot tick by tick:

- the vertical force F_z (N), over every tick both runs reached;
- the CoP x and y (m, world), over the ticks where the foot carries more than
  ``min_fz`` (default 20 N) in both runs (the CoP of an unloaded foot is undefined).

Writes ``compare.json`` (RMS and max differences, the window compared, each run's
success) and ``compare_soles.png`` (both traces per foot) atomically into the output
folder, and prints the table.

The output folder is a run folder (``cosim.run_folder``: checked before any work,
refused if it holds another run unless ``--overwrite``; the two walks are its child
runs). ``--runs`` accepts only two folders that each hold a *complete* walk
(``run.json`` status ``complete``) of the same scenario (same contents), controller
mode, seed and control period; anything else is refused (exit status 2) before any
computation. Exit status 0 when the comparison is written, 3 if a walk stopped on a
solver failure, 130 / 143 when interrupted.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from sole_fem.gait import SIDES

FEET = SIDES  # sole_fem.gait: the one list of sides
#: A foot carrying less than this (N) in either run has no CoP to compare.
MIN_FZ = 20.0

__all__ = ["compare_logs", "plot_comparison", "compare_runs", "check_runs", "register", "MIN_FZ", "MATCH_KEYS"]


def _trace(log: dict, foot: str):
    t = np.asarray(log["truth.t"], float)
    f = np.asarray(log[f"truth.{foot}.force"], float)
    c = np.asarray(log[f"truth.{foot}.cop"], float)
    if f.ndim != 2 or f.shape[1] < 3 or c.ndim != 2 or c.shape[1] < 2 or len(f) != len(t):
        raise ValueError(
            f"log signal truth.{foot}.force / .cop has an unexpected shape {f.shape} / {c.shape}; expected (T, 3)"
        )
    return t, f[:, 2], c[:, :2]


def compare_logs(log_a: dict, log_b: dict, min_fz: float = MIN_FZ) -> dict:
    """RMS / max differences of the per-foot F_z and CoP of two run logs (dicts of
    arrays, as ``cosim.logs.read_npz`` returns), tick by tick over the ticks both
    runs have (the runs must share the control period and start time)."""
    if not (math.isfinite(min_fz) and min_fz >= 0):
        raise ValueError(f"min_fz must be a finite force >= 0 N, got {min_fz!r}")
    for name, log in (("first", log_a), ("second", log_b)):
        missing = [
            k
            for k in ("truth.t", "truth.right.force", "truth.right.cop", "truth.left.force", "truth.left.cop")
            if k not in log
        ]
        if missing:
            raise ValueError(f"the {name} run log lacks {', '.join(missing)}: is it a softsole walk log.npz?")
    out: dict[str, Any] = {"min_fz_N": float(min_fz), "feet": {}}
    for foot in FEET:
        ta, fa, ca = _trace(log_a, foot)
        tb, fb, cb = _trace(log_b, foot)
        n = min(len(ta), len(tb))
        if n == 0:
            raise ValueError("a run log has no ticks")
        if not np.allclose(ta[:n], tb[:n], atol=1e-6):
            raise ValueError(
                "the two runs' ticks are not at the same times (different control "
                "period or start): they cannot be compared tick by tick"
            )
        dfz = fa[:n] - fb[:n]
        loaded = (
            (fa[:n] > min_fz)
            & (fb[:n] > min_fz)
            & np.all(np.isfinite(ca[:n]), axis=1)
            & np.all(np.isfinite(cb[:n]), axis=1)
        )
        dc = (ca[:n] - cb[:n])[loaded]
        rms = lambda v: float(np.sqrt(np.mean(v**2))) if len(v) else float("nan")  # noqa: E731
        amax = lambda v: float(np.max(np.abs(v))) if len(v) else float("nan")  # noqa: E731
        out["feet"][foot] = {
            "fz_rms_N": rms(dfz),
            "fz_max_N": amax(dfz),
            "fz_mean_N": [float(np.mean(fa[:n])), float(np.mean(fb[:n]))],
            "cop_x_rms_m": rms(dc[:, 0]) if len(dc) else float("nan"),
            "cop_y_rms_m": rms(dc[:, 1]) if len(dc) else float("nan"),
            "cop_max_m": amax(np.linalg.norm(dc, axis=1)) if len(dc) else float("nan"),
            "loaded_ticks": int(loaded.sum()),
        }
        out["t_start_s"], out["t_end_s"], out["ticks"] = float(ta[0]), float(ta[n - 1]), int(n)
    return out


def plot_comparison(log_a: dict, log_b: dict, labels, path, title: str = "") -> Path:
    """Both runs' per-foot F_z and CoP x, y over time (PNG, written atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure

    fig, ax = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
    for j, foot in enumerate(FEET):
        for log, lab, style in ((log_a, labels[0], "-"), (log_b, labels[1], "--")):
            t, fz, cop = _trace(log, foot)
            ax[0, j].plot(t, fz, style, lw=1.0, label=lab)
            ax[1, j].plot(t, cop[:, 0] * 100, style, lw=1.0, label=lab)
            ax[2, j].plot(t, cop[:, 1] * 100, style, lw=1.0, label=lab)
        ax[0, j].set_title(f"{foot} foot")
        ax[0, j].set_ylabel("F_z (N)")
        ax[1, j].set_ylabel("CoP x (cm, world)")
        ax[2, j].set_ylabel("CoP y (cm, world)")
        ax[2, j].set_xlabel("time (s)")
        for a in ax[:, j]:
            a.grid(alpha=0.3)
        ax[0, j].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    p = save_figure(fig, path, dpi=110)
    return p


#: What two runs must share to be compared tick by tick (run.json inputs).
MATCH_KEYS = ("scenario_digest", "mode", "seed", "control_period_s")


def check_runs(runs) -> list[dict]:
    """The manifests of two run folders that hold complete, comparable walks; else
    ``InputError`` naming the folder and what is wrong (see module docstring)."""
    from cosim.run_folder import require_complete
    from sole_fem.errors import InputError

    runs = [Path(r) for r in runs]
    if len(runs) != 2:
        raise InputError(f"--runs needs two run folders, got {len(runs)}")
    manifests = [require_complete(r, kind="walk", what="--runs folder") for r in runs]
    for r in runs:
        for name in ("log.npz", "summary.json"):
            if not (r / name).is_file():
                raise InputError(f"--runs folder {str(r)!r} is marked complete but has no {name}")
    a, b = (m.get("inputs", {}) for m in manifests)
    for key in MATCH_KEYS:
        if a.get(key) != b.get(key):
            what = "scenario contents" if key == "scenario_digest" else key
            raise InputError(
                f"--runs {runs[0]} and {runs[1]} differ in {what} ({a.get('scenario') if key == 'scenario_digest' else a.get(key)!r} "
                f"vs {b.get('scenario') if key == 'scenario_digest' else b.get(key)!r}); allowed: two walks of the same scenario, "
                "mode, seed and control period (only the sole may differ)"
            )
    return manifests


def compare_runs(
    scenario: str = "paper_flat",
    soles=("ffrf", "bed"),
    mode: str = "closed_loop",
    seed: int = 0,
    out_dir="out/compare_soles",
    runs=None,
    progress: bool = True,
    min_fz: float = MIN_FZ,
    overwrite: bool = False,
    stop=None,
) -> dict:
    """Run (or read, ``runs`` = two run folders) the two soles' walks and write the
    comparison into ``out_dir``. Returns the comparison dict (see module docstring);
    ``cmp["status"]`` is ``complete`` or, when ``stop`` ended a walk, ``interrupted``.
    Raises ``SolverError`` if a walk stopped on a solver failure."""
    from cosim.logs import read_npz, write_json
    from cosim.run_folder import RunFolder
    from cosim.scenario import MODES, SOLE_KINDS, load_scenario
    from sole_fem.errors import InputError, SolverError

    out_dir = Path(out_dir) if out_dir is not None and str(out_dir).strip() else out_dir
    soles = tuple(soles)
    if len(soles) != 2:
        raise ValueError(f"compare two soles, got {soles!r}")
    if not (math.isfinite(min_fz) and min_fz >= 0):
        raise ValueError(f"min_fz must be a finite force >= 0 N, got {min_fz!r}")
    summaries = []
    if runs is not None:
        check_runs(runs)
        runs = [Path(r) for r in runs]
        if out_dir is not None and any(Path(out_dir).resolve() == r.resolve() for r in runs):
            raise InputError(f"--out {str(out_dir)!r} is one of the --runs folders; allowed: another folder")
        folder = RunFolder.create(
            out_dir, "compare-soles", overwrite=overwrite, inputs={"runs": [str(r) for r in runs]}
        )
        logs = []
        for r in runs:
            logs.append(read_npz(r / "log.npz"))
            summaries.append(json.loads((r / "summary.json").read_text()))
        labels = [str(s.get("sole", r.name)) for s, r in zip(summaries, runs)]
    else:
        from cosim.loop import run_scenario

        sc = load_scenario(scenario)
        for s in soles:
            if s not in SOLE_KINDS:
                raise ValueError(f"sole {s!r} is unknown; allowed: {', '.join(SOLE_KINDS)}")
        if mode not in MODES:
            raise ValueError(f"mode {mode!r} is unknown; allowed: {', '.join(MODES)}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed {seed!r} is invalid; allowed: an integer >= 0")
        folder = RunFolder.create(
            out_dir,
            "compare-soles",
            overwrite=overwrite,
            inputs={"scenario": sc.name, "soles": list(soles), "mode": mode, "seed": seed},
        )
        logs, labels = [], list(soles)
        for sole in soles:
            res = run_scenario(
                sc, mode=mode, sole=sole, seed=seed, out_dir=out_dir / f"{sole}", progress=progress, stop=stop
            )
            if res.status == "interrupted":
                folder.finish("interrupted")
                return {"status": "interrupted", "runs": [res.summary()]}
            if res.status == "error":
                folder.finish("error", error=f"{sole} walk: {res.error}")
                raise SolverError(f"the {sole} walk stopped: {res.error} (its log is in {out_dir / sole}/)")
            logs.append(res.log)
            summaries.append(res.summary())
    cmp = compare_logs(logs[0], logs[1], min_fz=min_fz)
    keep = (
        "scenario",
        "mode",
        "sole",
        "success",
        "fell",
        "failure",
        "rtf",
        "sim_time_s",
        "wall_time_s",
        "com_rms_error_m",
        "zmp_rms_error_m",
        "out_dir",
    )
    cmp["runs"] = [{k: s.get(k) for k in keep if k in s} for s in summaries]
    cmp["labels"] = labels
    name = summaries[0].get("scenario", scenario)
    cmp["plot"] = str(
        plot_comparison(
            logs[0],
            logs[1],
            labels,
            out_dir / "compare_soles.png",
            title=f"{name}: {labels[0]} (solid) against {labels[1]} (dashed) — ground-truth contact",
        )
    )
    cmp["status"] = "complete"
    write_json(out_dir / "compare.json", cmp)
    folder.finish("complete")
    return cmp


def comparison_lines(cmp: dict) -> list[str]:
    a, b = cmp["labels"]
    lines = [
        f"{a} vs {b}, t = {cmp['t_start_s']:.2f}..{cmp['t_end_s']:.2f} s ({cmp['ticks']} ticks; "
        f"CoP where both feet carry > {cmp['min_fz_N']:.0f} N)",
        f"  {'foot':6s} {'Fz rms':>9s} {'Fz max':>9s} {'CoPx rms':>9s} {'CoPy rms':>9s} {'CoP max':>9s}",
    ]
    for foot, d in cmp["feet"].items():
        lines.append(
            f"  {foot:6s} {d['fz_rms_N']:7.1f} N {d['fz_max_N']:7.1f} N "
            f"{d['cop_x_rms_m'] * 1e3:6.1f} mm {d['cop_y_rms_m'] * 1e3:6.1f} mm "
            f"{d['cop_max_m'] * 1e3:6.1f} mm"
        )
    for r in cmp.get("runs", []):
        ok = "walks" if r.get("success") else f"fails ({r.get('failure', '')})"
        lines.append(f"  {r.get('sole', '?')}: {ok}; RTF {r.get('rtf', float('nan')):.3g}")
    return lines


def register(subparsers) -> None:
    from cosim.scenario import MODES, SOLE_KINDS
    from cosim.walk_cli import _seed

    p = subparsers.add_parser(
        "compare-soles",
        help="run one walk with two soles (default ffrf and bed) and compare their per-foot force and CoP traces",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("--scenario", default="paper_flat", help="scenario name or .toml (default paper_flat)")
    p.add_argument(
        "--soles",
        nargs=2,
        default=["ffrf", "bed"],
        choices=SOLE_KINDS,
        metavar=("A", "B"),
        help="the two soles (default ffrf bed)",
    )
    p.add_argument("--mode", default="closed_loop", choices=MODES, help="controller mode (default closed_loop)")
    p.add_argument("--seed", type=_seed, default=0, help="sensor-noise seed (default 0)")
    p.add_argument(
        "--runs",
        nargs=2,
        default=None,
        metavar=("DIR_A", "DIR_B"),
        help="compare two finished softsole walk folders instead of running",
    )
    p.add_argument("--out", default=None, help="output folder (default out/compare_soles/<scenario>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a comparison already in the output folder (its files are removed first)",
    )
    p.set_defaults(func=_cmd)


def _cmd(args) -> int:
    from cosim.run_folder import RunFolder
    from cosim.stop_signals import StopSignals

    out = args.out if args.out is not None else f"out/compare_soles/{Path(args.scenario).stem}"
    if args.runs is not None:
        check_runs(args.runs)
    RunFolder.check(out, overwrite=args.overwrite)
    with StopSignals() as stop:
        cmp = compare_runs(
            args.scenario,
            soles=args.soles,
            mode=args.mode,
            seed=args.seed,
            out_dir=out,
            runs=args.runs,
            progress=not args.no_progress,
            overwrite=args.overwrite,
            stop=stop,
        )
    if cmp.get("status") == "interrupted":
        print(f"softsole compare-soles: interrupted; {out} is marked interrupted", file=sys.stderr)
        return stop.exit_status or 130
    for line in comparison_lines(cmp):
        print(line)
    print(f"  files in {out}/")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from cosim.cli import main

    sys.exit(main(["compare-soles", *sys.argv[1:]]))
