"""Counting a campaign's rows: success, failure modes, cells, intervals and factor bins.

- a cell is (scenario, mode, sole); a row succeeded when its ``outcome`` is ``success``;
- rates carry their 95 % Wilson score interval
  (``scipy.stats.binomtest(...).proportion_ci(method="wilson")``);
- modes compared on the same samples use the exact McNemar test of the discordant
  pairs (a two-sided binomial test, p = 0.5);
- a range factor is tabulated in ``N_BINS`` equal bins, a levels factor per level.
"""

from __future__ import annotations

N_BINS = 5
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


def cell(row) -> tuple:
    return tuple(row.get(k) for k in CELL_KEYS)


def cells(rows) -> list[tuple]:
    out = []
    for r in rows:
        c = cell(r)
        if c not in out:
            out.append(c)
    return out


def cell_name(c) -> str:
    return " / ".join(str(x) for x in c)


def rate_text(k: int, n: int) -> str:
    if n == 0:
        return "—"
    lo, hi = wilson(k, n)
    return f"{100 * k / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] ({k}/{n})"


def fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def bins(spec_factor, values):
    """(label, predicate) per level or bin of a factor."""
    if spec_factor.levels is not None:
        return [(fmt(lv), (lambda v, lv=lv: v == lv)) for lv in spec_factor.levels], list(spec_factor.levels)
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
