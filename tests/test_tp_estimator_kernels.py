"""walking_control.tp_estimator_kernels: one tick of the T_p estimate equals the
recursive least squares written out in Python, sample for sample; short inputs change
nothing."""

import math

import numpy as np
import pytest

from walking_control.tp_estimator import TpEstimator, TpEstimatorConfig
from walking_control.tp_estimator_kernels import STATE, _tp_update, tp_update

DT = 0.005


class _Reference:
    """The estimate's formulas in plain Python (tp_estimator's module docstring)."""

    def __init__(self, cfg, tp0):
        self.cfg, self.tp0 = cfg, tp0
        self.a, self.P, self.samples, self.quiet = math.exp(-DT / tp0), 1e12, 0, 0
        self.raw = self.prev = None
        self.f = [0.0] * 4

    def tp(self):
        return self.tp0 if self.samples < self.cfg.min_samples else -DT / math.log(self.a)

    def update(self, u, y, valid, switch):
        cfg = self.cfg
        raw = (float(u[0]), float(u[1]), float(y[0]), float(y[1]))
        if not (valid and cfg.enabled and all(map(math.isfinite, raw))):
            self.raw = self.prev = None
            return self.tp()
        prev, self.raw = self.raw, raw
        if prev is None:
            return self.tp()
        if switch or max(abs(raw[0] - prev[0]), abs(raw[1] - prev[1])) > cfg.max_command_step:
            self.quiet = int(math.ceil(1.0 / (cfg.band_hz * DT)))
        beta = 1.0 - math.exp(-2.0 * math.pi * cfg.band_hz * DT)
        f = self.f
        for i in range(4):
            f[i] += beta * ((raw[i] - prev[i]) - f[i])
        pf, self.prev = self.prev, list(f)
        if pf is None:
            return self.tp()
        if self.quiet > 0:
            self.quiet -= 1
            return self.tp()
        a, P, lam = self.a, self.P, math.exp(-DT / cfg.memory)
        for ax in (0, 1):
            phi, target = pf[2 + ax] - pf[ax], f[2 + ax] - pf[ax]
            if abs(phi) < cfg.min_excitation:
                continue
            k = P * phi / (lam + phi * P * phi)
            a += k * (target - phi * a)
            P = (P - k * phi * P) / lam
            self.samples += 1
        self.a = min(max(a, math.exp(-DT / cfg.tp_min)), math.exp(-DT / cfg.tp_max))
        self.P = min(P, 1e14)
        return self.tp()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kernel_equals_the_reference_sample_for_sample(seed):
    rng = np.random.default_rng(seed)
    cfg = TpEstimatorConfig(min_samples=20)
    est, ref = TpEstimator(cfg, 0.11, DT), _Reference(cfg, 0.11)
    y = np.zeros(2)
    for k in range(2000):
        u = 0.02 * np.array([math.sin(0.03 * k), math.cos(0.021 * k)]) + rng.normal(size=2) * 1e-4
        u += 0.03 if k % 400 > 200 else 0.0  # command jumps too
        y = y + (1.0 - math.exp(-DT / 0.13)) * (u - y) + rng.normal(size=2) * 1e-5
        meas = y.copy()
        if k % 150 == 7:
            meas[1] = math.nan
        valid, switch = k % 300 > 5, k % 250 == 0
        assert est.update(u, meas, valid, switch) == ref.update(u, meas, valid, switch)
    assert est.samples == ref.samples > 100
    assert est.tp != 0.11 and 0.1 < est.tp < 0.2  # updated from the prior (noisy: not exact here)


def test_short_inputs_return_nan_unchanged_and_the_class_raises():
    est = TpEstimator(None, 0.11, DT)
    for k in range(3):
        est.update(np.full(2, 0.01 * k), np.zeros(2), True)
    s = est._s.copy()
    for fn in (tp_update, _tp_update):
        assert math.isnan(fn(est._s, est._params, np.zeros(1), np.zeros(2), True, False))
    np.testing.assert_array_equal(est._s, s)
    assert est._s[STATE["has_raw"]] == 1.0
    with pytest.raises(ValueError, match=r"\(2,\) ZMPs"):
        est.update([0.0], [0.0, 0.0], True)
    assert est.update((0.01, 0.0), [0.0, 0.0], True) == 0.11  # sequences are taken as arrays
