"""The co-simulated robot's answer to foot-offset steps, and the admittance margins the
default pole keeps on it (what the default λ_a = −50 s⁻¹ is chosen from)."""

import numpy as np
import pytest

from cosim.admittance_ident import fit_fopdt, identify, margins
from walking_control.admittance import AdmittanceConfig

DT = 0.005


def test_fopdt_fit_recovers_a_known_response():
    k = np.arange(1, 21)
    y = 0.6 * np.where(k > 2, 1 - np.exp(-(k - 2) * DT / 0.02), 0.0)
    r, d, tau = fit_fopdt(y, DT)
    assert r == pytest.approx(0.6, rel=0.02) and d == 2 and tau == pytest.approx(0.02, rel=0.1)


@pytest.fixture(scope="module")
def flat():
    return identify("paper_flat")


@pytest.fixture(scope="module")
def gravel():
    return identify("paper_gravel")


def _row(ident, phase, row):
    return next(s for s in ident.steps if s["phase"] == phase and s["row"] == row)


def test_the_robot_is_softer_and_slower_than_the_sole_model(flat):
    """In double support the CoP follows a tilt step with a lag of tens of ms to a fraction
    of what the sole alone would give: the joints are in series with the foam."""
    x = _row(flat, "dsp", "x_CoP")
    assert 0.2 < x["r"] < 0.9 and x["lag_s"] > 0.01
    assert _row(flat, "dsp", "F_z")["r"] < 0.5
    assert abs(_row(flat, "dsp", "x_CoP")["fz"] - 191.3) < 20  # identified at the nominal load


def test_default_pole_keeps_a_gain_margin_where_the_papers_does_not(flat, gravel):
    """At the nominal load the default λ_a = −50 s⁻¹ keeps every identified row stable
    with a gain margin above 3 on both terrains (measured: 7.3 or more); the paper's
    −200 s⁻¹ is stable on flat ground with less than 2 on the double-support x_CoP row,
    so a sole model that is off by a factor 2 tips it over (and its load law multiplies r
    up to 19 at 10 N, docs §4). On gravel the double-support answer is softer than on flat
    ground. (How much softer depends on how the foot rests on the stones: the paper's
    margin there was 1.6 with the terrain on a 1 mm grid, 4.3 on the 0.5 mm grid, so it is
    not asserted; docs/stabilizer.md §4.)"""
    lam = AdmittanceConfig().lambda_a
    for ident in (flat, gravel):
        for m in margins(ident, lam):
            if np.isfinite(m["gain_margin"]):
                assert m["radius"] < 1.0 and m["gain_margin"] > 3.0, m
    paper = [m["gain_margin"] for m in margins(flat, -200.0) if np.isfinite(m["gain_margin"])]
    assert 1.0 < min(paper) < 2.0
    assert 0 < _row(gravel, "dsp", "y_CoP")["r"] < 0.5 * _row(flat, "dsp", "y_CoP")["r"]
