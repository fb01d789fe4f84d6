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

N_BINS = 5
#: model-error factors and their nominal value (the envelope is grown around it)
MISMATCH_NOMINAL = {
    "sole_stiffness_scale": 1.0,
    "tp_scale": 1.0,
    "payload": 0.0,
    "joint_stiffness_scale": 1.0,
    "ft_bias": 0.0,
    "stone_max": None,
}
CELL_KEYS = ("scenario", "mode", "sole")


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of k successes in n trials (NaN, NaN for n = 0)."""
    if n == 0:
        return float("nan"), float("nan")
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def mcnemar_p(only_a: int, only_b: int) -> float:
    """Exact two-sided McNemar p-value of the discordant pairs (1 when there are none)."""
    if only_a + only_b == 0:
        return 1.0
    from scipy.stats import binomtest

    return float(binomtest(min(only_a, only_b), only_a + only_b, 0.5).pvalue)


def ok(row) -> bool:
    return row.get("outcome") == "success"


def failure_mode(row) -> str:
    """The failure mode of a row that did not succeed (first matching reason)."""
    outcome = row.get("outcome")
    if outcome == "bad_input":
        return "bad input"
    if outcome == "error":
        err = str(row.get("error") or "")
        return "internal error: " + (err.split(":", 1)[0] or "unknown")
    text = str(row.get("failure") or "")
    if row.get("fell") or "fell" in text:
        return "fell"
    if "other than the soles" in text:
        return "another body touched the ground"
    if "plan not completed" in text:
        return "stopped short"
    if "final COM" in text:
        return "final COM off target"
    return "other"


def _cell(row) -> tuple:
    return tuple(row.get(k) for k in CELL_KEYS)


def _cells(rows) -> list[tuple]:
    out = []
    for r in rows:
        c = _cell(r)
        if c not in out:
            out.append(c)
    return out


def _cell_name(c) -> str:
    return " / ".join(str(x) for x in c)


def _rate_text(k: int, n: int) -> str:
    if n == 0:
        return "—"
    lo, hi = wilson(k, n)
    return f"{100 * k / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] ({k}/{n})"


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _bins(spec_factor, values):
    """(label, predicate) per level or bin of a factor."""
    if spec_factor.levels is not None:
        return [(_fmt(lv), (lambda v, lv=lv: v == lv)) for lv in spec_factor.levels], list(spec_factor.levels)
    lo, hi = (float(x) for x in spec_factor.range)
    if spec_factor.integer and hi - lo + 1 <= N_BINS:
        levels = list(range(int(lo), int(hi) + 1))
        return [(str(lv), (lambda v, lv=lv: v == lv)) for lv in levels], levels
    edges = [lo + (hi - lo) * i / N_BINS for i in range(N_BINS + 1)]
    out, centres = [], []
    for i in range(N_BINS):
        a, b = edges[i], edges[i + 1]
        last = i == N_BINS - 1
        out.append(
            (
                f"[{a:.4g}, {b:.4g}{']' if last else ')'}",
                (lambda v, a=a, b=b, last=last: v is not None and a <= v and (v <= b if last else v < b)),
            )
        )
        centres.append(0.5 * (a + b))
    return out, centres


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
    for c in _cells(rows):
        cr = [r for r in rows if _cell(r) == c]
        lines.append(f"| {c[0]} | {c[1]} | {c[2]} | {len(cr)} | {_rate_text(sum(map(ok, cr)), len(cr))} |")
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
    for c in _cells(rows):
        cr = [r for r in rows if _cell(r) == c and ok(r)]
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
    cells = _cells(rows)
    for f in spec.factors:
        if f.levels is not None and len(f.levels) == 1:
            continue  # held fixed: stated in the summary
        if fx.FACTORS[f.name].integer and f.range is not None:
            continue  # seeds drawn from a range have no order: bins of them mean nothing
        bins, xs = _bins(f, [r.get(f.name) for r in rows])
        unit = fx.FACTORS[f.name].unit
        lines += [
            f"## Success rate per `{f.name}`" + (f" [{unit}]" if unit else ""),
            "",
            "| " + f.name + " | " + " | ".join(_cell_name(c) for c in cells) + " |",
            "|---|" + "---|" * len(cells),
        ]
        rates: dict[tuple, list[tuple[int, int]]] = {c: [] for c in cells}
        for label, pred in bins:
            cols = []
            for c in cells:
                sel = [r for r in rows if _cell(r) == c and fx.applies_row(f.name, r) and pred(r.get(f.name))]
                k, n = sum(map(ok, sel)), len(sel)
                cols.append(_rate_text(k, n))
                rates[c].append((k, n))
            lines.append(f"| {label} | " + " | ".join(cols) + " |")
        lines.append("")
        numeric = all(isinstance(x, (int, float)) for x in xs)
        files.append(_plot_factor(out / f"success_{f.name}.png", f.name, unit, bins, xs, numeric, rates))
        lines += [f"![success per {f.name}](success_{f.name}.png)", ""]
    return lines


def _plot_factor(path, name, unit, bins, xs, numeric, rates):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    pos = list(xs) if numeric else list(range(len(bins)))
    for j, (c, kn) in enumerate(rates.items()):
        px, py, lo, hi = [], [], [], []
        for x, (k, n) in zip(pos, kn):
            if n == 0:
                continue
            a, b = wilson(k, n)
            px.append(x)
            py.append(k / n)
            lo.append(k / n - a)
            hi.append(b - k / n)
        shift = 0.0
        if len(pos) > 1 and len(rates) > 1:
            span = (max(pos) - min(pos)) / max(len(pos) - 1, 1)
            shift = (j - (len(rates) - 1) / 2) * 0.06 * span
        ax.errorbar([x + shift for x in px], py, yerr=[lo, hi], marker="o", capsize=3, label=_cell_name(c))
    if not numeric:
        ax.set_xticks(pos, [b[0] for b in bins])
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel(name + (f" [{unit}]" if unit else ""))
    ax.set_ylabel("success rate (95 % Wilson)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return Path(path)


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
    dir_bins = _bins(dir_f, [])[0] if dir_f else [("0 (nominal)", lambda v: True)]
    phase_bins = _bins(phase_f, [])[0] if phase_f else [("ssp (nominal)", lambda v: True)]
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
    for c in _cells(rows):
        for dl, dp in dir_bins:
            for pl, pp in phase_bins:
                sel = [r for r in rows if _cell(r) == c and dp(r.get("push_direction")) and pp(r.get("push_phase"))]
                if not sel:
                    continue
                good = [r["push_impulse"] for r in sel if ok(r)]
                bad = [r["push_impulse"] for r in sel if not ok(r) and r.get("outcome") == "failed"]
                big = max(good) if good else None
                small = min(bad) if bad else None
                env[(c, dl, pl)] = (big, small)
                lines.append(
                    f"| {c[0]} | {c[1]} | {c[2]} | {dl} | {pl} | {_fmt(big) if big is not None else '—'} "
                    f"| {_fmt(small) if small is not None else 'none failed'} | "
                    f"{_rate_text(len(good), len(sel))} |"
                )
    lines.append("")
    if env:
        files.append(
            _plot_push(
                out / "push_envelope.png", env, [d for d, _ in dir_bins], [p for p, _ in phase_bins], _cells(rows)
            )
        )
        lines += ["![push envelope](push_envelope.png)", ""]
    return lines


def _plot_push(path, env, dirs, phases, cells):
    """Per phase: for each direction, a bar per cell up to the largest push survived
    and an x at the smallest push that failed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure

    panel = max(5.0, 0.45 * len(dirs) * len(cells) + 2.0)
    fig, axes = plt.subplots(1, len(phases), figsize=(panel * len(phases), 4.4), squeeze=False, sharey=True)
    width = 0.8 / max(len(cells), 1)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, ph in zip(axes[0], phases):
        for j, c in enumerate(cells):
            x = [i - 0.4 + width * (j + 0.5) for i in range(len(dirs))]
            big = [env.get((c, d, ph), (None, None))[0] for d in dirs]
            small = [env.get((c, d, ph), (None, None))[1] for d in dirs]
            color = colors[j % len(colors)]
            ax.bar(
                x,
                [0.0 if b is None else b for b in big],
                width=0.9 * width,
                color=color,
                alpha=0.7,
                label=f"{_cell_name(c)}: survived",
            )
            ax.plot(
                x,
                [float("nan") if v is None else v for v in small],
                "x",
                color=color,
                markersize=9,
                markeredgewidth=2,
                label=f"{_cell_name(c)}: failed",
            )
        ax.set_xticks(range(len(dirs)), dirs, fontsize=8)
        ax.set_title(f"phase {ph}", fontsize=9)
        ax.set_xlabel("push direction [deg] (0 forward, 90 left)")
        ax.grid(alpha=0.3, axis="y")
    axes[0][0].set_ylabel("push impulse [N·s]")
    top = axes[0][0].get_ylim()[1]
    axes[0][0].set_ylim(0.0, 1.35 * top)  # room for the legend
    axes[0][-1].legend(fontsize=7, loc="upper right", ncol=2)
    fig.suptitle("largest push survived (bars) and smallest push failed (x)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return Path(path)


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
        for c in _cells(rows):
            sel = [
                r
                for r in rows
                if _cell(r) == c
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
                window = f"none (fails at {_fmt(nominal)})"
            else:
                lo = max(below) if below else None
                hi = min(above) if above else None
                lo_txt = f"({_fmt(lo)}" if lo is not None else f"[{_fmt(vals[0])}"
                hi_txt = f"{_fmt(hi)})" if hi is not None else f"{_fmt(vals[-1])}]"
                window = f"{lo_txt}, {hi_txt}"
            span = f"{_fmt(min(good))} … {_fmt(max(good))}" if good else "—"
            lines.append(
                f"| `{f.name}` | {c[0]} | {c[1]} | {c[2]} | {window} | {span} | {_rate_text(len(good), len(sel))} |"
            )
    lines.append("")
    files.append(_plot_mismatch(out / "mismatch.png", mism, rows))
    return lines + ["![mismatch](mismatch.png)", ""]


def _plot_mismatch(path, mism, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure

    n = len(mism)
    pairs = [(mism[i], mism[j]) for i in range(n) for j in range(i + 1, n)] or [(mism[0], None)]
    cols = min(3, len(pairs))
    nrow = math.ceil(len(pairs) / cols)
    fig, axes = plt.subplots(nrow, cols, figsize=(4.0 * cols, 3.4 * nrow), squeeze=False)
    for ax, (a, b) in zip(axes.ravel(), pairs):
        for good, style in (
            (True, dict(marker="o", color="tab:green", label="walks")),
            (False, dict(marker="x", color="tab:red", label="fails")),
        ):
            sel = [r for r in rows if ok(r) == good and r.get("outcome") in ("success", "failed")]
            xs = [r.get(a.name) for r in sel]
            ys = [r.get(b.name) for r in sel] if b is not None else [int(good)] * len(sel)
            ax.scatter(xs, ys, s=14, alpha=0.7, linestyle="none", **style)
        ax.set_xlabel(a.name, fontsize=8)
        ax.set_ylabel(b.name if b is not None else "walks", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(pairs) :]:
        ax.axis("off")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return Path(path)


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
        params = ", ".join(f"{n} = {_fmt(r.get(n))}" for n in names if r.get(n) is not None)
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
