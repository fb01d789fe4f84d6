"""The admittance loop's margins (``walking_control.admittance_margins``): closed forms
without lag or delay, and the default pole's margin against the paper's."""

import pytest

from walking_control.admittance import AdmittanceConfig
from walking_control.admittance_margins import cop_loop_radius, critical_gain


def test_loop_radius_matches_the_closed_forms():
    """No lag, no delay: the error shrinks by |1 − g r| per tick; one extra tick of delay:
    z² − z + g r = 0, stable iff g r < 1."""
    for g, r in ((1.0, 1.0), (0.25, 0.7), (1.0, 2.5), (0.5, 3.9)):
        assert cop_loop_radius(g, r) == pytest.approx(abs(1.0 - g * r), abs=1e-12)
    assert cop_loop_radius(0.99, 1.0, delay_ticks=1) < 1.0 < cop_loop_radius(1.01, 1.0, delay_ticks=1)
    assert critical_gain(1.0, 1) == pytest.approx(1.0, rel=1e-9)
    assert critical_gain(0.5) == pytest.approx(4.0, rel=1e-9)  # |1 − g r| = 1 at g r = 2
    # a lag and more dead time only shrink the stable range
    assert critical_gain(1.0, 2, 0.02) < critical_gain(1.0, 1, 0.02) <= critical_gain(1.0, 0, 0.02)


def test_the_default_pole_keeps_a_margin_where_the_papers_has_none():
    """On a plant with two extra ticks of dead time and a 20 ms lag (the order of what the
    co-simulated robot shows, cosim.admittance_ident), the paper's λ_a dt = −1 needs the
    robot to be at most 0.53 as stiff as the model; the default −50 s⁻¹ allows 2.1."""
    dt = 0.005
    g_paper, g_default = 200.0 * dt, -AdmittanceConfig().lambda_a * dt
    gc = critical_gain(1.0, 2, 0.02, dt)
    assert 0.5 < gc < 0.56
    assert g_paper > gc and g_default * 2.0 < gc
    with pytest.raises(ValueError, match="ratio"):
        critical_gain(-0.3)
