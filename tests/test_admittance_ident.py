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
    lam = AdmittanceConfig().lambda_a
    for ident in (flat, gravel):
        for m in margins(ident, lam):
            if np.isfinite(m["gain_margin"]):
                assert m["radius"] < 1.0 and m["gain_margin"] > 2.5, m
    # the paper's dead-beat pole: on gravel in single support, unstable on the identified plant
    paper = {(m["phase"], m["row"]): m for m in margins(gravel, -200.0)}
    assert paper[("ssp", "x_CoP")]["gain_margin"] < 1.0
    # on flat ground it is stable, but a sole model 2x too soft would tip it over
    flat_paper = {(m["phase"], m["row"]): m for m in margins(flat, -200.0)}
    assert 1.0 < flat_paper[("dsp", "x_CoP")]["gain_margin"] < 2.5
