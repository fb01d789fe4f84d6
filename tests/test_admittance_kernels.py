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


def _law(k=1.3):
    """foot_kf's law for a constant k_f (the "ssp" code of sole_fem.kf_law.kf_of)."""
    from walking_control.admittance_kernels import kf_spec

    return kf_spec(1, [200.0, 0.5, 1.5, k, 0.0, 0.0, 0.0], [0.0], [0.0])


def _params(J_inv, rl, ol, g, tau, fz_min):
    return np.r_[J_inv.ravel(), rl, ol, g, tau, fz_min]


@pytest.mark.parametrize("compiled_kernels", [True, False])
@pytest.mark.parametrize("target_fz", [300.0, 5.0])  # CoP tracked / not (leaks)
def test_support_tick_is_tracking_error_then_admittance_step(compiled_kernels, target_fz):
    """A support foot's fused tick equals its two kernels called in turn, flags and
    clamps included, in the row's slots, and fails on a non-finite wrench."""
    from walking_control import admittance_kernels as ak

    tick, err_fn, step_fn = (
        (ak.foot_tick, ak.tracking_error, ak.admittance_step)
        if compiled_kernels
        else (ak._foot_tick, ak._tracking_error, ak._admittance_step)
    )
    rng = np.random.default_rng(3)
    target = np.array([2.0, -1.0, target_fz, 0.012, -0.006, 0.1])
    w = wrench_from_mu(np.array([1.0, 0.5, 250.0, -0.004, 0.005, 0.2]))
    prev = rng.normal(size=ak.ROW_SIZE) * 1e-3
    off = prev[0:6].copy()
    J_inv = rng.normal(size=(6, 6))
    rl, ol = np.full(6, 0.05), np.full(6, 0.02)
    params = _params(J_inv, rl, ol, 50.0, 0.4, 10.0)
    assert params.shape == (ak.PARAMS_SIZE,)
    row = np.empty(ak.ROW_SIZE)
    code = tick(ak.SUPPORT, target, w, prev, params, 0.005, _law(), row)
    mu_ref, err_ref, o_ref, r_ref = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    code_ref = err_fn(target, w, 10.0, mu_ref, err_ref)
    clamped_ref = step_fn(off, err_ref, err_ref, False, True, code_ref >= 2, 50.0, 1.3, J_inv, 0.4, rl, ol, 0.005,
                          o_ref, r_ref)  # fmt: skip
    assert code == code_ref == (3 if target_fz >= 10.0 else 1)
    assert row[31] == clamped_ref and row[30] == float(code >= 2)
    for name, ref in (("offset", o_ref), ("rate", r_ref), ("mu", mu_ref), ("error", err_ref), ("returned", o_ref)):
        a, b = ak.ROW[name]
        assert row[a:b].tolist() == ref.tolist(), name
    bad = w.copy()
    bad[0] = np.inf
    assert tick(ak.SUPPORT, target, bad, prev, params, 0.005, _law(), row) == -1


@pytest.mark.parametrize("compiled_kernels", [True, False])
def test_swing_and_hold_ticks(compiled_kernels):
    """Swing: the offset leaks (−δ/τ, clamped), the error is zero, μ kept; hold: δ kept,
    δ̇ = 0, μ, the error and the CoP flag kept; feet_tick is foot_tick of each foot."""
    from walking_control import admittance_kernels as ak

    tick, feet = (ak.foot_tick, ak.feet_tick) if compiled_kernels else (ak._foot_tick, ak._feet_tick)
    rng = np.random.default_rng(5)
    prev = rng.normal(size=ak.ROW_SIZE) * 1e-2
    prev[30], prev[31] = 1.0, 5.0
    J_inv = rng.normal(size=(6, 6))
    params = _params(J_inv, np.full(6, 0.05), np.full(6, 0.02), 50.0, 0.4, 10.0)
    z = np.zeros(6)
    row = np.empty(ak.ROW_SIZE)
    assert tick(ak.LEAK, z, z, prev, params, 0.005, _law(), row) == 0
    rate = np.clip(-prev[0:6] / 0.4, -0.05, 0.05)
    np.testing.assert_array_equal(row[6:12], rate)
    np.testing.assert_array_equal(row[0:6], np.clip(prev[0:6] + rate * 0.005, -0.02, 0.02))
    np.testing.assert_array_equal(row[24:30], row[0:6])
    assert row[12:18].tolist() == prev[12:18].tolist() and row[18:24].tolist() == [0.0] * 6 and row[30] == 0.0
    assert tick(ak.HOLD, z, z, prev, params, 0.005, _law(), row) == 0
    assert row[0:6].tolist() == prev[0:6].tolist() == row[24:30].tolist()
    assert row[6:12].tolist() == [0.0] * 6 and row[31] == 0.0
    assert row[12:24].tolist() == prev[12:24].tolist() and row[30] == 1.0
    # both feet at once
    targets = np.array([[2.0, -1.0, 300.0, 0.012, -0.006, 0.1], [0.0] * 6])
    wrenches = np.array([wrench_from_mu(np.array([1.0, 0.5, 250.0, -0.004, 0.005, 0.2])), [0.0] * 6])
    prev_L = prev[::-1].copy()
    out = np.empty((2, ak.ROW_SIZE))
    clamped = feet(ak.SUPPORT, ak.LEAK, targets, wrenches, prev, prev_L, params, 0.005, _law(), out)
    r0, r1 = np.empty(ak.ROW_SIZE), np.empty(ak.ROW_SIZE)
    tick(ak.SUPPORT, targets[0], wrenches[0], prev, params, 0.005, _law(), r0)
    tick(ak.LEAK, targets[1], wrenches[1], prev_L, params, 0.005, _law(), r1)
    assert out[0].tolist() == r0.tolist() and out[1].tolist() == r1.tolist()
    assert clamped == int(r0[31]) | (int(r1[31]) << 12) and clamped >> 12 != 0  # the leak hits a clamp
    wrenches[1, 2] = np.nan
    assert feet(ak.HOLD, ak.SUPPORT, targets, wrenches, prev, prev_L, params, 0.005, _law(), out) == -2


@pytest.mark.parametrize("compiled_kernels", [True, False])
def test_foot_kf_is_the_sole_models_law(compiled_kernels):
    """The admittance's k_f is SoleModel.kf (one definition, sole_fem.kf_law.kf_of) for
    every law, numpy.interp of the fitted tables, and F_z0/max(F_z, fz_min) for a sole
    without a fitted law; the default sole's loglog table at its nodes."""
    from sole_fem.model import SoleModel
    from walking_control import admittance_kernels as ak

    kf = ak.foot_kf if compiled_kernels else ak._foot_kf
    sole = SoleModel.default()
    fitted = sole.fz_law["fitted"]
    r, k = np.array(fitted["fz_over_fz0"]), np.array(fitted["kf"])
    for fz in (-5.0, 0.0, 20.0, 0.25 * sole.fz0, 150.0, sole.fz0, 230.0, 2.0 * sole.fz0, 900.0):
        for phase in ("dsp", "ssp", "fitted"):
            assert kf(fz, ak.kf_spec(*sole.kf_law(phase)), 10.0) == sole.kf(max(fz, 0.0), phase), (fz, phase)
        x = np.log(max(fz, 0.0) / sole.fz0) if fz > 0 else -np.inf
        want = np.exp(np.interp(x, np.log(r), np.log(k))) if fz > 0 else k[0]
        assert sole.kf(max(fz, 0.0), "fitted") == pytest.approx(want, rel=1e-14)
    for node_r, node_k in zip(r, k):
        assert sole.kf(node_r * sole.fz0, "fitted") == pytest.approx(node_k, rel=1e-14)
    table = {"kind": "table", "fz_over_fz0": [0.0, 1.0, 2.0], "kf": [0.2, 1.0, 1.4]}
    power = {"kind": "power", "exponent": 0.5, "kf_min": 0.3, "kf_max": 2.0}
    for law, want_fn in ((table, lambda q: np.interp(q, [0.0, 1.0, 2.0], [0.2, 1.0, 1.4])),
                         (power, lambda q: min(max(max(q, 1e-12) ** 0.5, 0.3), 2.0))):  # fmt: skip
        sole.fz_law["fitted"] = law
        spec = ak.kf_spec(*sole.kf_law("fitted"))
        for fz in (0.0, 30.0, 0.5 * sole.fz0, 1.3 * sole.fz0, 3.0 * sole.fz0):
            assert kf(fz, spec, 10.0) == sole.kf(fz, "fitted") == pytest.approx(want_fn(fz / sole.fz0), rel=1e-14)
    linear = ak.kf_spec(ak.LINEAR_LAW, [sole.fz0], [0.0], [0.0])
    assert kf(5.0, linear, 10.0) == sole.fz0 / 10.0
    assert kf(150.0, linear, 10.0) == sole.fz0 / 150.0
