"""A campaign's report: ``campaign.md`` and PNGs, from its rows (no simulation).

- success rate of every cell (scenario × mode × sole) with its 95 % Wilson interval
  (``scipy.stats.binomtest(...).proportion_ci(method="wilson")``);
- success rate per factor level (a range factor in 5 equal bins; not for seeds drawn
  from a range, which have no order), per cell, with intervals, and one PNG per
  factor (``success_<factor>.png``);
- modes compared on the same samples: for every pair of modes, how many samples
  both / only one / neither walked, and the exact McNemar test of the discordant
  pairs (a two-sided binomial test, p = 0.5);
- envelopes: the push (largest impulse survived and smallest one failed, per
  direction and phase; ``push_envelope.png``) and the mismatch (per model-error
  factor, the widest interval around the nominal value in which no run failed, and
  where successes and failures lie; ``mismatch.png``);
- failure modes (fell / stopped short / another body touched the ground / final COM
  off target / internal error / bad input) and every failure with its factor values
  and the ``softsole walk`` command that repeats it.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from pathlib import Path

from cosim.campaign import factors as fx
from cosim.campaign import stats as st
from cosim.campaign.report_plots import plot_factor, plot_mismatch, plot_push
from cosim.campaign.stats import CELL_KEYS, N_BINS, failure_mode, mcnemar_p, ok, wilson

__all__ = [
    "CELL_KEYS",
    "MISMATCH_NOMINAL",
    "METRICS",
    "N_BINS",
    "failure_mode",
    "mcnemar_p",
    "ok",
    "shown_path",
    "wilson",
    "write_report",
]

#: model-error factors and their nominal value (the envelope is grown around it)
MISMATCH_NOMINAL = {
    "sole_stiffness_scale": 1.0,
    "tp_scale": 1.0,
    "payload": 0.0,
    "joint_stiffness_scale": 1.0,
    "ft_bias": 0.0,
    "stone_max": None,
}

# ------------------------------------------------------------------------ sections


def shown_path(path: Path | str) -> str:
    """A shipped spec as ``data/campaigns/NAME.toml`` (the report reads the same on every
    machine); any other spec as given."""
    from cosim.campaign.spec import CAMPAIGN_DIR

    p = Path(path)
    try:
        return str(Path("data", "campaigns") / p.resolve().relative_to(CAMPAIGN_DIR))
    except ValueError:
        return str(path)


def _summary_section(spec, rows, n_total) -> list[str]:
    counts = Counter(r["outcome"] for r in rows)
    lines = [f"# Campaign `{spec.name}`", ""]
    if spec.description:
        lines += [spec.description, ""]
    design = (
        f"Latin hypercube of {spec.samples} samples (seed {spec.seed})"
        if spec.design == "lhs"
        else "full grid of the levels"
    )
    lines += [
        f"- spec: `{shown_path(spec.path)}`" if spec.path else f"- spec: {spec.name}",
        f"- design: {design}; factors: "
        + (
            ", ".join(
                f"`{f.name}` " + (f"levels {list(f.levels)}" if f.levels is not None else f"range {list(f.range)}")
                for f in spec.factors
            )
            or "none"
        ),
        f"- scenarios: {', '.join(spec.scenarios)}; modes: {', '.join(spec.modes)}; soles: {', '.join(spec.soles)}; "
        f"controller: {spec.controller}",
        f"- runs: {len(rows)} of {n_total} done"
        + ("" if len(rows) == n_total else " (incomplete: rerun the same command to resume)"),
        "- outcomes: " + ", ".join(f"{k} {counts.get(k, 0)}" for k in ("success", "failed", "bad_input", "error")),
    ]
    codes = Counter(r.get("code") or "unknown" for r in rows)
    if len(codes) > 1:
        lines.append(
            "- **rows from several code versions**: " + ", ".join(f"`{c}` ({n})" for c, n in codes.most_common())
        )
    elif codes:
        lines.append(f"- code: `{next(iter(codes))}`")
    walls = sorted(
        r["run_wall_s"] for r in rows if isinstance(r.get("run_wall_s"), float) and math.isfinite(r["run_wall_s"])
    )
    if walls:
        lines.append(
            f"- wall time per run: median {walls[len(walls) // 2]:.1f} s, "
            f"total {sum(walls) / 60:.1f} min of worker time"
        )
    lines += [
        "",
        "## Success rate (95 % Wilson interval)",
        "",
        "| scenario | mode | sole | runs | success rate |",
        "|---|---|---|---|---|",
    ]
    for c in st.cells(rows):
        cr = [r for r in rows if st.cell(r) == c]
        lines.append(f"| {c[0]} | {c[1]} | {c[2]} | {len(cr)} | {st.rate_text(sum(map(ok, cr)), len(cr))} |")
    return lines + [""]


#: The metrics tabulated per cell (runs.parquet column, label, scale to the unit shown).
METRICS = (
    ("final_com_error_m", "final COM error (cm)", 100.0),
    ("com_rms_error_m", "COM RMS error (cm)", 100.0),
    ("observer_com_rms_error_m", "observer COM RMS error (cm)", 100.0),
    ("max_landing_error_m", "largest landing error (cm)", 100.0),
    ("tilt_clamp_fraction", "tilt clamp binding (% of loaded ticks)", 100.0),
)


def _metrics_section(rows) -> list[str]:
    """Median / 95th percentile / max of each of METRICS over the runs of each cell that
    walked to the end (a fall's errors measure the fall, not the walk)."""
    import numpy as np

    lines = [
        "## Metrics of the walks that succeeded (median / 95th percentile / max)",
        "",
        "| scenario | mode | sole | runs | " + " | ".join(label for _, label, _ in METRICS) + " |",
        "|---|---|---|---|" + "---|" * len(METRICS),
    ]
    for c in st.cells(rows):
        cr = [r for r in rows if st.cell(r) == c and ok(r)]
        if not cr:
            continue
        cols = []
        for key, _, scale in METRICS:
            v = np.array([r.get(key) for r in cr if isinstance(r.get(key), (int, float))], float) * scale
            v = v[np.isfinite(v)]
            cols.append(f"{np.median(v):.2f} / {np.percentile(v, 95):.2f} / {v.max():.2f}" if v.size else "—")
        lines.append(f"| {c[0]} | {c[1]} | {c[2]} | {len(cr)} | " + " | ".join(cols) + " |")
    return lines + [""]


def _factor_sections(spec, rows, out: Path, files: list) -> list[str]:
    lines = []
    cells = st.cells(rows)
    for f in spec.factors:
        if f.levels is not None and len(f.levels) == 1:
            continue  # held fixed: stated in the summary
        if fx.FACTORS[f.name].integer and f.range is not None:
            continue  # seeds drawn from a range have no order: bins of them mean nothing
        bins, xs = st.bins(f, [r.get(f.name) for r in rows])
        unit = fx.FACTORS[f.name].unit
        lines += [
            f"## Success rate per `{f.name}`" + (f" [{unit}]" if unit else ""),
            "",
            "| " + f.name + " | " + " | ".join(st.cell_name(c) for c in cells) + " |",
            "|---|" + "---|" * len(cells),
        ]
        rates: dict[tuple, list[tuple[int, int]]] = {c: [] for c in cells}
        for label, pred in bins:
            cols = []
            for c in cells:
                sel = [r for r in rows if st.cell(r) == c and fx.applies_row(f.name, r) and pred(r.get(f.name))]
                k, n = sum(map(ok, sel)), len(sel)
                cols.append(st.rate_text(k, n))
                rates[c].append((k, n))
            lines.append(f"| {label} | " + " | ".join(cols) + " |")
        lines.append("")
        numeric = all(isinstance(x, (int, float)) for x in xs)
        files.append(plot_factor(out / f"success_{f.name}.png", f.name, unit, bins, xs, numeric, rates))
        lines += [f"![success per {f.name}](success_{f.name}.png)", ""]
    return lines


def _modes_section(spec, rows) -> list[str]:
    if len(spec.modes) < 2:
        return []
    lines = [
        "## Modes compared on the same samples",
        "",
        "Each sample (factor values) is walked by every mode; pairs by sample. "
        "p: exact McNemar test on the samples where exactly one of the two modes walks.",
        "",
        "| scenario | sole | A | B | both walk | only A | only B | neither | p |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    by: defaultdict[tuple, dict[str, bool]] = defaultdict(dict)
    for r in rows:
        by[(r["scenario"], r["sole"], r["sample"])][r["mode"]] = ok(r)
    groups = sorted({(k[0], k[1]) for k in by}, key=str)
    for sc, sole in groups:
        for i, a in enumerate(spec.modes):
            for b in spec.modes[i + 1 :]:
                t: Counter[tuple[bool, bool]] = Counter()
                for key, res in by.items():
                    if key[:2] == (sc, sole) and a in res and b in res:
                        t[(res[a], res[b])] += 1
                if not t:
                    continue
                lines.append(
                    f"| {sc} | {sole} | {a} | {b} | {t[(True, True)]} | {t[(True, False)]} | "
                    f"{t[(False, True)]} | {t[(False, False)]} | "
                    f"{mcnemar_p(t[(True, False)], t[(False, True)]):.3g} |"
                )
    return lines + [""]


def _push_section(spec, rows, out: Path, files: list) -> list[str]:
    names = {f.name: f for f in spec.factors}
    if "push_impulse" not in names:
        return []
    dir_f, phase_f = names.get("push_direction"), names.get("push_phase")
    dir_bins = st.bins(dir_f, [])[0] if dir_f else [("0 (nominal)", lambda v: True)]
    phase_bins = st.bins(phase_f, [])[0] if phase_f else [("ssp (nominal)", lambda v: True)]
    lines = [
        "## Push envelope",
        "",
        "Largest push impulse survived and smallest one that made the robot fail, per "
        "direction (deg, 0 = forward, 90 = left) and phase. A survived push larger than a "
        "failed one means the boundary is not sharp there (other factors matter).",
        "",
        "| scenario | mode | sole | direction | phase | largest survived [N·s] | smallest failed [N·s] "
        "| success rate |",
        "|---|---|---|---|---|---|---|---|",
    ]
    env = {}
    for c in st.cells(rows):
        for dl, dp in dir_bins:
            for pl, pp in phase_bins:
                sel = [r for r in rows if st.cell(r) == c and dp(r.get("push_direction")) and pp(r.get("push_phase"))]
                if not sel:
                    continue
                good = [r["push_impulse"] for r in sel if ok(r)]
                bad = [r["push_impulse"] for r in sel if not ok(r) and r.get("outcome") == "failed"]
                big = max(good) if good else None
                small = min(bad) if bad else None
                env[(c, dl, pl)] = (big, small)
                lines.append(
                    f"| {c[0]} | {c[1]} | {c[2]} | {dl} | {pl} | {st.fmt(big) if big is not None else '—'} "
                    f"| {st.fmt(small) if small is not None else 'none failed'} | "
                    f"{st.rate_text(len(good), len(sel))} |"
                )
    lines.append("")
    if env:
        files.append(
            plot_push(
                out / "push_envelope.png", env, [d for d, _ in dir_bins], [p for p, _ in phase_bins], st.cells(rows)
            )
        )
        lines += ["![push envelope](push_envelope.png)", ""]
    return lines


def _mismatch_section(spec, rows, out: Path, files: list) -> list[str]:
    mism = [f for f in spec.factors if f.name in MISMATCH_NOMINAL and not (f.levels is not None and len(f.levels) == 1)]
    if not mism:
        return []
    lines = [
        "## Mismatch envelope",
        "",
        "Per model-error factor and cell: the widest interval around the nominal value in "
        "which no run failed (over all values of the other factors, so it is conservative), "
        "and the span of the values that walked.",
        "",
        "| factor | scenario | mode | sole | no failure within | walked from … to | success rate |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in mism:
        for c in st.cells(rows):
            sel = [
                r
                for r in rows
                if st.cell(r) == c
                and r.get(f.name) is not None
                and fx.applies_row(f.name, r)
                and r.get("outcome") in ("success", "failed")
            ]
            if not sel:
                continue
            nominal = MISMATCH_NOMINAL[f.name]
            vals = sorted({r[f.name] for r in sel})
            if nominal is None or not vals[0] <= nominal <= vals[-1]:
                nominal = min(vals, key=lambda v: abs(v - (nominal if nominal is not None else vals[0])))
            fails = [r[f.name] for r in sel if not ok(r)]
            below = [v for v in fails if v < nominal]
            above = [v for v in fails if v > nominal]
            at = [v for v in fails if v == nominal]
            good = [r[f.name] for r in sel if ok(r)]
            if at:
                window = f"none (fails at {st.fmt(nominal)})"
            else:
                lo = max(below) if below else None
                hi = min(above) if above else None
                lo_txt = f"({st.fmt(lo)}" if lo is not None else f"[{st.fmt(vals[0])}"
                hi_txt = f"{st.fmt(hi)})" if hi is not None else f"{st.fmt(vals[-1])}]"
                window = f"{lo_txt}, {hi_txt}"
            span = f"{st.fmt(min(good))} … {st.fmt(max(good))}" if good else "—"
            lines.append(
                f"| `{f.name}` | {c[0]} | {c[1]} | {c[2]} | {window} | {span} | {st.rate_text(len(good), len(sel))} |"
            )
    lines.append("")
    files.append(plot_mismatch(out / "mismatch.png", mism, rows))
    return lines + ["![mismatch](mismatch.png)", ""]


def _failure_sections(spec, rows) -> list[str]:
    bad = [r for r in rows if not ok(r)]
    lines = ["## Failure modes", ""]
    if not bad:
        return lines + ["No run failed.", ""]
    modes = Counter(failure_mode(r) for r in bad)
    lines += ["| failure mode | runs |", "|---|---|"]
    lines += [f"| {m} | {n} |" for m, n in modes.most_common()]
    lines += ["", "## Every failure", "", "Each command repeats the run alone (same seeds, same perturbation).", ""]
    names = [f.name for f in spec.factors]
    for r in bad:
        params = ", ".join(f"{n} = {st.fmt(r.get(n))}" for n in names if r.get(n) is not None)
        why = r.get("error") if r.get("outcome") in ("error", "bad_input") else r.get("failure")
        t = r.get("sim_time_s")
        at = f" at {t:.2f} s" if r.get("fell") and isinstance(t, float) else ""
        lines += [
            f"- `{r['run_id']}` {r['scenario']} / {r['mode']} / {r['sole']}, sample {r['sample']}"
            f" ({params or 'nominal'}): **{failure_mode(r)}{at}** — {why}",
            f"  `{r['command']}`",
        ]
    return lines + [""]


def write_report(spec, rows: list[dict], out_dir, n_total: int | None = None) -> list[Path]:
    """Write ``campaign.md`` and its PNGs into ``out_dir`` from ``rows`` (the runs of
    ``spec`` done so far, of ``n_total`` in its design); returns the paths written."""
    from sole_fem.atomic import write_text

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    total = len(rows) if n_total is None else n_total
    files: list[Path] = []
    lines = _summary_section(spec, rows, total)
    if rows:
        lines += _metrics_section(rows)
        lines += _factor_sections(spec, rows, out, files)
        lines += _modes_section(spec, rows)
        lines += _push_section(spec, rows, out, files)
        lines += _mismatch_section(spec, rows, out, files)
        lines += _failure_sections(spec, rows)
    md = out / "campaign.md"
    write_text(md, "\n".join(lines).rstrip() + "\n")
    return [md] + files
