"""The k_f laws as one scalar function (``sole_fem.kf_law.kf_of``): each law against its
closed form or ``numpy.interp``, beyond the table ends constant."""

import math

import numpy as np
import pytest

from sole_fem.kf_law import KF_LAWS, kf_of, log_table

FZ0 = 191.3
P = [FZ0, 0.5, 1.5, 0.9, -0.8, 0.3, 4.0]  # F_z0, kf_min, kf_max, kf_ssp, exponent, fitted min / max


@pytest.mark.parametrize("fz", [0.0, 20.0, 0.5 * FZ0, FZ0, 1.4 * FZ0, 3.0 * FZ0])
def test_the_papers_laws_and_the_power_law(fz):
    r = fz / FZ0
    assert kf_of(fz, KF_LAWS["dsp"], P, [0.0], [0.0]) == min(max(r, 0.5), 1.5)
    assert kf_of(fz, KF_LAWS["ssp"], P, [0.0], [0.0]) == 0.9
    want = min(max(max(r, 1e-12) ** -0.8, 0.3), 4.0)
    assert kf_of(fz, KF_LAWS["power"], P, [0.0], [0.0]) == pytest.approx(want, rel=1e-15)


def test_tables_are_numpys_interpolation_constant_beyond_the_ends():
    xs, ys = [0.2, 0.6, 1.0, 1.8], [3.0, 1.6, 1.0, 0.7]
    lx, ly = log_table(tuple(xs), tuple(ys))
    for r in np.linspace(0.0, 2.5, 41):
        fz = r * FZ0
        got = kf_of(fz, KF_LAWS["table"], P, xs, ys)
        assert got == pytest.approx(np.interp(r, xs, ys), rel=1e-14, abs=1e-15)
        want = math.exp(np.interp(math.log(max(r, 1e-300)), lx, ly))
        assert kf_of(fz, KF_LAWS["loglog_table"], P, lx, ly) == pytest.approx(want, rel=1e-14)
    assert kf_of(10 * FZ0, KF_LAWS["table"], P, xs, ys) == 0.7
    assert kf_of(0.0, KF_LAWS["loglog_table"], P, lx, ly) == pytest.approx(3.0, rel=1e-14)
