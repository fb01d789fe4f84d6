"""The paper's headline experiment: every controller mode on flat ground and on gravel.

Pajon et al. (2017, §VI-B) report: without a sole-deformation estimator (our
``rigid`` mode) HRP-4 could not walk on gravel, with or without soft soles; with
the offline estimator (``open_loop``) it walked on flat ground but not on gravel;
with the closed-loop controller (``closed_loop``) it walked on both.

``run_ablation(out_dir, scenarios, modes, soles, seed, controllers)`` runs each
combination with ``cosim.loop.run_scenario`` (each run's logs and figures in
``out_dir/<scenario>-<mode>-<sole>-<controller>/``) and writes ``ablation.json`` (one
row per run: scenario, mode, sole, controller preset, success, the metrics, the paper's
outcome) and ``ablation.md`` (the same as a table), atomically. The controller presets
(``walking_control.config.PRESETS``): ``default`` — this package's stabilizer (leg
odometry, online pattern, robust admittance; docs/stabilizer.md) — and ``paper`` — the
paper's controller exactly. Both only differ in ``closed_loop``: ``open_loop`` and
``rigid`` are the paper's feed-forward baselines in either preset (the estimate they log
differs, the robot's motion does not). ``ablation_rows`` /
``ablation_markdown`` / ``write_ablation`` format given rows (no simulation).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from cosim.scenario import MODES

DEFAULT_SCENARIOS = ("paper_flat", "paper_gravel")

#: What the paper reports for (terrain kind, mode): True = walked, False = did not,
#: None = not reported.
PAPER_OUTCOME = {
    ("flat", "closed_loop"): True,
    ("flat", "open_loop"): True,
    ("flat", "rigid"): None,
    ("gravel", "closed_loop"): True,
    ("gravel", "open_loop"): False,
    ("gravel", "rigid"): False,
}

#: With rigid feet (``sole="rigid"``) the paper reports only "without a deformation
#: estimator, HRP-4 was unable to walk on gravel without and with soft soles" (§VI-B).
PAPER_OUTCOME_RIGID_FEET = {("gravel", "rigid"): False}

ROW_KEYS = (
    "scenario",
    "terrain",
    "mode",
    "sole",
    "controller",
    "seed",
    "success",
    "paper_success",
    "agrees_with_paper",
    "fell",
    "plan_completed",
    "non_sole_contact",
    "com_rms_error_m",
    "zmp_rms_error_m",
    "max_zmp_outside_support_m",
    "min_zmp_margin_m",
    "final_com_error_m",
    "observer_com_rms_error_m",
    "max_landing_error_m",
    "final_feet_drift_m",
    "final_com_error_feet_m",
    "tilt_clamp_fraction",
    "tilt_clamp_fraction_low_load",
    "fallback_events",
    "tp_estimate_s",
    "min_pelvis_height_m",
    "sim_time_s",
    "wall_time_s",
    "rtf",
    "status",
    "failure",
    "error",
)


def ablation_row(summary: dict) -> dict:
    """One ablation row from a run summary (``RunResult.summary()``)."""
    terrain = summary.get("terrain")
    table: Mapping[tuple, bool | None] = PAPER_OUTCOME_RIGID_FEET if summary.get("sole") == "rigid" else PAPER_OUTCOME
    paper = table.get((terrain, summary["mode"]))
    row = {k: summary.get(k) for k in ROW_KEYS}
    row["paper_success"] = paper
    row["agrees_with_paper"] = None if paper is None else bool(summary["success"]) == paper
    return row


def _cm(v) -> str:
    return "—" if v is None else f"{100 * v:.1f}"


def _num(v) -> str:
    return "—" if v is None else f"{v:.2f}"


def _yes(v) -> str:
    return "—" if v is None else ("yes" if v else "no")


def ablation_markdown(rows: list[dict], command: str | None = None) -> str:
    """The ablation rows as a Markdown table with the paper's outcome next to ours;
    ``command``: the command that made them (stated under the title)."""
    lines = [
        "# Ablation: controller modes on flat ground and gravel",
        "",
        *([f"Made by `{command}`.", ""] if command else []),
        "Paper (Pajon et al. 2017, §VI-B): rigid (no deformation estimator) fails on gravel; "
        "open loop walks on flat ground, not on gravel; closed loop walks on both. With rigid "
        "feet (sole 'rigid') it reports only that rigid mode fails on gravel.",
        "",
        "Metrics (cosim.metrics): errors are horizontal, true COM / true contact ZMP against the "
        "WPG references; 'max ZMP outside' is the robot's measured ZMP against the true support "
        "polygon; 'min ZMP margin' the true ZMP's closest approach to the support edge; 'sim time' "
        "ends at the plan's end + settle time, or at the fall.",
        "",
        "Controller: `default` is this package's stabilizer (leg odometry, online pattern, robust "
        "admittance), `paper` the paper's controller exactly (docs/stabilizer.md); they differ in "
        "closed loop only. 'observer' is the COM estimate's RMS error, 'landing' the largest distance "
        "of a landed foot from its planned footstep, 'drift' of a final foot from its planned pose, "
        "'clamp < 135 N' the fraction of loaded foot-ticks at 10–135 N with the admittance's tilt "
        "rate on its clamp.",
        "",
        "| scenario | mode | sole | controller | success | paper | agrees | fell | sim time (s) "
        "| COM RMS (cm) | ZMP RMS (cm) | final COM err (cm) | observer (cm) | landing (cm) | drift (cm) "
        "| clamp < 135 N | min ZMP margin (cm) | RTF | failure |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        rtf = "—" if r.get("rtf") is None else f"{r['rtf']:.2f}"
        failure = (r.get("failure") or "").replace("|", "/")
        clamp = r.get("tilt_clamp_fraction_low_load")
        clamp = "—" if clamp is None or r["mode"] != "closed_loop" else f"{100 * clamp:.0f} %"
        lines.append(
            f"| {r['scenario']} | {r['mode']} | {r['sole']} | {r.get('controller') or '—'} | "
            f"{_yes(r['success'])} | {_yes(r['paper_success'])} | {_yes(r['agrees_with_paper'])} | "
            f"{_yes(r.get('fell'))} | {_num(r.get('sim_time_s'))} | {_cm(r.get('com_rms_error_m'))} | "
            f"{_cm(r.get('zmp_rms_error_m'))} | {_cm(r.get('final_com_error_m'))} | "
            f"{_cm(r.get('observer_com_rms_error_m'))} | {_cm(r.get('max_landing_error_m'))} | "
            f"{_cm(r.get('final_feet_drift_m'))} | {clamp} | {_cm(r.get('min_zmp_margin_m'))} | "
            f"{rtf} | {failure} |"
        )
    n_rep = [r for r in rows if r["agrees_with_paper"] is not None]
    agree = sum(1 for r in n_rep if r["agrees_with_paper"])
    lines += ["", f"Agreement with the paper: {agree} of {len(n_rep)} reported outcomes.", ""]
    return "\n".join(lines)


def write_ablation(rows: list[dict], out_dir, command: str | None = None) -> dict:
    """Write ``ablation.json`` and ``ablation.md`` into ``out_dir`` (atomically)."""
    from cosim.logs import write_json
    from sole_fem.atomic import write_text

    out = Path(out_dir)
    return {
        "json": write_json(out / "ablation.json", {"command": command, "rows": rows}),
        "md": write_text(out / "ablation.md", ablation_markdown(rows, command)),
    }


def run_ablation(
    out_dir,
    scenarios=DEFAULT_SCENARIOS,
    modes=MODES,
    soles=("bed",),
    seed: int = 0,
    progress: bool = True,
    plots: bool = True,
    echo=None,
    ffrf_patches=None,
    overwrite: bool = False,
    stop=None,
    controllers=("default", "paper"),
) -> list[dict]:
    """Run every (scenario, mode, sole, controller preset), write the tables, return the rows.

    ``out_dir`` is a run folder (``cosim.run_folder``) whose child runs are the walks;
    ``overwrite`` replaces an ablation already there; ``stop`` (polled after every
    tick) ends the ablation after the walk it interrupts (folder ``interrupted``)."""
    from cosim.loop import run_scenario
    from cosim.run_folder import RunFolder
    from cosim.scenario import SOLE_KINDS, load_scenario

    for m in modes:
        if m not in MODES:
            raise ValueError(f"mode {m!r} is unknown; allowed: {', '.join(MODES)}")
    for s in soles:
        if s not in SOLE_KINDS:
            raise ValueError(f"sole {s!r} is unknown; allowed: {', '.join(SOLE_KINDS)}")
    from walking_control.config import PRESETS

    for c in controllers:
        if c not in PRESETS:
            raise ValueError(f"controller {c!r} is unknown; allowed: {', '.join(PRESETS)}")
    loaded = [load_scenario(s) for s in scenarios]  # fail early on a bad name
    out = Path(out_dir)
    folder = RunFolder.create(
        out,
        "ablation",
        overwrite=overwrite,
        inputs={
            "scenarios": [sc.name for sc in loaded],
            "modes": list(modes),
            "soles": list(soles),
            "seed": seed,
            "controllers": list(controllers),
        },
    )
    command = (
        f"softsole ablation --scenarios {' '.join(sc.name for sc in loaded)} --modes {' '.join(modes)} "
        f"--soles {' '.join(soles)} --controllers {' '.join(controllers)} --seed {seed}"
    )
    rows = []
    for sc in loaded:
        for sole in soles:
            for mode in modes:
                for ctl in controllers:
                    res = run_scenario(
                        sc,
                        mode=mode,
                        sole=sole,
                        seed=seed,
                        out_dir=out / f"{sc.name}-{mode}-{sole}-{ctl}",
                        progress=progress,
                        plots=plots,
                        ffrf_patches=ffrf_patches if sole in ("ffrf", "modal") else None,
                        overwrite=overwrite,
                        stop=stop,
                        controller=ctl,
                    )
                    row = ablation_row({**res.summary(), "status": res.status})
                    rows.append(row)
                    if echo is not None:
                        echo(row)
                    write_ablation(rows, out, command)  # keep the tables current after every run
                    if res.status == "interrupted":
                        folder.finish("interrupted")
                        return rows
    folder.finish(
        "error" if any(r.get("error") for r in rows) else "complete",
        error="; ".join(r["error"] for r in rows if r.get("error")),
    )
    return rows
