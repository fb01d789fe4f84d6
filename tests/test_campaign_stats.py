"""cosim.campaign.stats: Wilson intervals, the McNemar test, failure modes, factor bins."""

from __future__ import annotations

import pytest

from cosim.campaign.spec import spec_from_dict
from cosim.campaign.stats import bins, cells, failure_mode, mcnemar_p, rate_text, wilson


def test_wilson_interval_known_values():
    """Wilson score interval, z = 1.96: 5/10 -> 0.5 ± 0.2634; 0/10 -> [0, z²/(n + z²)]."""
    lo, hi = wilson(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    lo, hi = wilson(0, 10)
    assert lo == pytest.approx(0.0, abs=1e-12) and hi == pytest.approx(1.95996**2 / (10 + 1.95996**2), abs=1e-4)
    lo, hi = wilson(100, 100)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(0.963, abs=1e-3)  # "100 %" is at least 96 %


def test_mcnemar():
    assert mcnemar_p(0, 0) == 1.0
    assert mcnemar_p(6, 0) == pytest.approx(2 * 0.5**6)  # two-sided exact binomial
    assert mcnemar_p(3, 3) == pytest.approx(1.0)


def test_failure_modes():
    assert failure_mode({"outcome": "failed", "fell": True, "failure": "plan not completed; fell"}) == "fell"
    assert failure_mode({"outcome": "failed", "fell": False, "failure": "final COM 6.0 cm"}) == "final COM off target"
    assert (
        failure_mode({"outcome": "error", "error": "RuntimeError: simulation failed"}) == "internal error: RuntimeError"
    )
    assert failure_mode({"outcome": "bad_input", "error": "ValueError: x"}) == "bad input"


def test_range_factor_in_equal_bins_with_closed_last_edge():
    spec = spec_from_dict(
        {
            "name": "b",
            "scenario": "paper_flat",
            "design": "lhs",
            "samples": 4,
            "factors": {"tp_scale": {"range": [0.5, 1.5]}},
        }
    )
    labelled, centres = bins(spec.factors[0], [])
    assert [lb for lb, _ in labelled] == ["[0.5, 0.7)", "[0.7, 0.9)", "[0.9, 1.1)", "[1.1, 1.3)", "[1.3, 1.5]"]
    assert centres == pytest.approx([0.6, 0.8, 1.0, 1.2, 1.4])
    inside = [sum(pred(v) for _, pred in labelled) for v in (0.5, 0.7, 1.0999, 1.5, 1.5001, None)]
    assert inside == [1, 1, 1, 1, 0, 0]  # every value in one bin, the top edge in the last


def test_cells_keep_first_seen_order_and_rates_read_with_their_interval():
    rows = [{"scenario": s, "mode": m, "sole": "bed"} for s, m in (("b", "x"), ("a", "y"), ("b", "x"))]
    assert cells(rows) == [("b", "x", "bed"), ("a", "y", "bed")]
    assert rate_text(5, 10) == "50 % [24, 76] (5/10)" and rate_text(0, 0) == "—"
