"""The paper's headline experiment: every controller mode on flat ground and on gravel.

Pajon et al. (2017, §VI-B) report: without a sole-deformation estimator (our
``rigid`` mode) HRP-4 could not walk on gravel, with or without soft soles; with
the offline estimator (``open_loop``) it walked on flat ground but not on gravel;
with the closed-loop controller (``closed_loop``) it walked on both.

``run_ablation(out_dir, scenarios, modes, soles, seed)`` runs each combination
with ``cosim.loop.run_scenario`` (each run's logs and figures in
``out_dir/<scenario>-<mode>-<sole>/``) and writes ``ablation.json`` (one row per
run: scenario, mode, sole, success, the metrics, the paper's outcome) and
``ablation.md`` (the same as a table), atomically. ``ablation_rows`` /
``ablation_markdown`` / ``write_ablation`` format given rows (no simulation).
"""
from __future__ import annotations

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

ROW_KEYS = (
    "scenario", "terrain", "mode", "sole", "seed", "success", "paper_success", "agrees_with_paper",
    "fell", "plan_completed", "non_sole_contact", "com_rms_error_m", "zmp_rms_error_m",
    "max_zmp_outside_support_m", "min_zmp_margin_m", "final_com_error_m", "observer_com_rms_error_m",
    "min_pelvis_height_m", "sim_time_s", "wall_time_s", "rtf", "failure", "error",
)


def ablation_row(summary: dict) -> dict:
    """One ablation row from a run summary (``RunResult.summary()``)."""
    terrain = summary.get("terrain")
    paper = PAPER_OUTCOME.get((terrain, summary["mode"]))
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


def ablation_markdown(rows: list[dict]) -> str:
    """The ablation rows as a Markdown table with the paper's outcome next to ours."""
    lines = [
        "# Ablation: controller modes on flat ground and gravel",
        "",
        "Paper (Pajon et al. 2017, §VI-B): rigid (no deformation estimator) fails on gravel; "
        "open loop walks on flat ground, not on gravel; closed loop walks on both.",
        "",
        "Metrics (cosim.metrics): errors are horizontal, true COM / true contact ZMP against the "
        "WPG references; 'max ZMP outside' is the robot's measured ZMP against the true support "
        "polygon; 'min ZMP margin' the true ZMP's closest approach to the support edge; 'sim time' "
        "ends at the plan's end + settle time, or at the fall.",
        "",
        "| scenario | mode | sole | success | paper | agrees | fell | sim time (s) | COM RMS (cm) "
        "| ZMP RMS (cm) | max ZMP outside (cm) | min ZMP margin (cm) | final COM err (cm) | RTF | failure |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        rtf = "—" if r.get("rtf") is None else f"{r['rtf']:.2f}"
        failure = (r.get("failure") or "").replace("|", "/")
        lines.append(
            f"| {r['scenario']} | {r['mode']} | {r['sole']} | {_yes(r['success'])} | "
            f"{_yes(r['paper_success'])} | {_yes(r['agrees_with_paper'])} | {_yes(r.get('fell'))} | "
            f"{_num(r.get('sim_time_s'))} | {_cm(r.get('com_rms_error_m'))} | {_cm(r.get('zmp_rms_error_m'))} | "
            f"{_cm(r.get('max_zmp_outside_support_m'))} | {_cm(r.get('min_zmp_margin_m'))} | "
            f"{_cm(r.get('final_com_error_m'))} | "
            f"{rtf} | {failure} |"
        )
    n_rep = [r for r in rows if r["agrees_with_paper"] is not None]
    agree = sum(1 for r in n_rep if r["agrees_with_paper"])
    lines += ["", f"Agreement with the paper: {agree} of {len(n_rep)} reported outcomes.", ""]
    return "\n".join(lines)


def write_ablation(rows: list[dict], out_dir) -> dict:
    """Write ``ablation.json`` and ``ablation.md`` into ``out_dir`` (atomically)."""
    from cosim.logs import atomic_write, write_json

    out = Path(out_dir)
    paths = {"json": write_json(out / "ablation.json", {"rows": rows}), "md": out / "ablation.md"}
    with atomic_write(paths["md"], "w") as fh:
        fh.write(ablation_markdown(rows))
    return paths


def run_ablation(out_dir, scenarios=DEFAULT_SCENARIOS, modes=MODES, soles=("bed",), seed: int = 0,
                 progress: bool = True, plots: bool = True, echo=None, ffrf_patches=None) -> list[dict]:
    """Run every (scenario, mode, sole), write the tables, return the rows."""
    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    for m in modes:
        if m not in MODES:
            raise ValueError(f"mode {m!r} is unknown; allowed: {', '.join(MODES)}")
    loaded = [load_scenario(s) for s in scenarios]  # fail early on a bad name
    out = Path(out_dir)
    rows = []
    for sc in loaded:
        for sole in soles:
            for mode in modes:
                res = run_scenario(sc, mode=mode, sole=sole, seed=seed,
                                   out_dir=out / f"{sc.name}-{mode}-{sole}", progress=progress, plots=plots,
                                   ffrf_patches=ffrf_patches if sole in ("ffrf", "modal") else None)
                row = ablation_row(res.summary())
                rows.append(row)
                if echo is not None:
                    echo(row)
                write_ablation(rows, out)  # keep the tables current after every run
    return rows
