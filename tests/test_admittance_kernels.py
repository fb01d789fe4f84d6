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


@pytest.mark.parametrize("compiled_kernels", [True, False])
@pytest.mark.parametrize("target_fz", [300.0, 5.0])  # CoP tracked / not (leaks)
def test_support_tick_is_tracking_error_then_admittance_step(compiled_kernels, target_fz):
    """The fused support-foot tick equals its two kernels called in turn, flags and clamps
    included, and writes nothing on a non-finite wrench."""
    from walking_control import admittance_kernels as ak

    tick, err_fn, step_fn = (
        (ak.support_tick, ak.tracking_error, ak.admittance_step)
        if compiled_kernels
        else (ak._support_tick, ak._tracking_error, ak._admittance_step)
    )
    rng = np.random.default_rng(3)
    target = np.array([2.0, -1.0, target_fz, 0.012, -0.006, 0.1])
    w = wrench_from_mu(np.array([1.0, 0.5, 250.0, -0.004, 0.005, 0.2]))
    off = rng.normal(size=6) * 1e-3
    J_inv = rng.normal(size=(6, 6))
    rl, ol = np.full(6, 0.05), np.full(6, 0.02)
    args = (-50.0, 1.3, J_inv, 0.4, rl, ol, 0.005)
    mu, err, o, r = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    code, clamped = tick(target, w, 10.0, mu, err, off, *args, o, r)
    mu_ref, err_ref, o_ref, r_ref = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    code_ref = err_fn(target, w, 10.0, mu_ref, err_ref)
    clamped_ref = step_fn(off, err_ref, err_ref, False, True, code_ref >= 2, *args, o_ref, r_ref)
    assert (code, clamped) == (code_ref, clamped_ref)
    assert code == (3 if target_fz >= 10.0 else 1)
    for got, ref in ((mu, mu_ref), (err, err_ref), (o, o_ref), (r, r_ref)):
        assert got.tolist() == ref.tolist()
    bad = w.copy()
    bad[0] = np.inf
    o[:] = 7.0
    assert tick(target, bad, 10.0, mu, err, off, *args, o, r) == (-1, 0)
    assert o.tolist() == [7.0] * 6
