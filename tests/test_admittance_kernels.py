"""walking_control.admittance_kernels: μ of a wrench, the tracked error and its flags
(compiled and plain Python alike)."""

import numpy as np
import pytest

from walking_control.admittance import wrench_from_mu
from walking_control.admittance_kernels import _sole_mu, _tracking_error, sole_mu, tracking_error


@pytest.mark.parametrize("mu_fn", [sole_mu, _sole_mu])
def test_sole_mu_inverts_wrench_from_mu_and_centres_a_light_foot(mu_fn):
    mu = np.array([3.0, -2.0, 250.0, 0.012, -0.004, 0.3])
    out = np.empty(6)
    assert mu_fn(wrench_from_mu(mu), 10.0, out)
    np.testing.assert_allclose(out, mu, rtol=0.0, atol=1e-15)
    light = np.array([1.0, 2.0, 5.0, 0.1, 0.2, 0.3])
    assert not mu_fn(light, 10.0, out)
    assert out.tolist() == [1.0, 2.0, 5.0, 0.0, 0.0, 0.3]


@pytest.mark.parametrize("err_fn", [tracking_error, _tracking_error])
def test_tracking_error_flags(err_fn):
    target = np.array([0.0, 0.0, 300.0, 0.01, 0.0, 0.0])
    w = wrench_from_mu(np.array([0.0, 0.0, 250.0, 0.0, 0.005, 0.0]))
    mu, err = np.empty(6), np.empty(6)
    assert err_fn(target, w, 10.0, mu, err) == 3  # valid and tracked
    np.testing.assert_allclose(err, [0.0, 0.0, 50.0, 0.01, -0.005, 0.0], atol=1e-15)
    low = target.copy()
    low[2] = 5.0  # a target too light to place its CoP: the CoP rows are not tracked
    assert err_fn(low, w, 10.0, mu, err) == 1
    assert err[3] == err[4] == 0.0 and err[2] == 5.0 - 250.0
    bad = w.copy()
    bad[4] = np.nan
    assert err_fn(target, bad, 10.0, mu, err) == -1
