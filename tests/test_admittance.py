"""Admittance control on the linear sole plant μ̇ = J δ̇: rate λ_a, clamps, leak-back."""

import math

import numpy as np
import pytest

from sole_fem.model import SoleModel
from walking_control.admittance import (
    AdmittanceConfig,
    AdmittanceController,
    FootAdmittance,
    mu_from_wrench,
    wrench_from_mu,
)

FZ0 = 39.0 * 9.81 / 2


def _sole(coupled=True):
    K6 = np.diag([2.0e5, 2.0e5, 1.6e6, 1.2e3, 3.5e3, 0.6e3])
    if coupled:  # shear/tilt coupling of a foam seen from its top face (symmetric, PD)
        K6[0, 4] = K6[4, 0] = -2.0e3
        K6[1, 3] = K6[3, 1] = 2.0e3
    return SoleModel.from_K6(K6, FZ0, 0.224, 0.13, 0.02)


def _run(adm, sole, mu0, mu_target, phase, dt, n, gain=1.0):
    """Close the loop on μ_{k+1} = μ_k + gain · J(F_z,k) (δ_{k+1} − δ_k)."""
    mu = np.array(mu0, dtype=float)
    errs = [mu_target - mu]
    for _ in range(n):
        J = gain * sole.J_at(mu[2], phase)
        before = adm.offset.copy()
        after = adm.update(mu_target, wrench_from_mu(mu), True, phase, dt)
        mu = mu + J @ (after - before)
        errs.append(mu_target - mu)
    return np.array(errs)


def test_jacobian_signs_match_docs_sole_model():
    J = _sole().J
    assert J[2, 2] < 0 and J[3, 4] > 0 and J[4, 3] < 0


def test_error_decays_at_rate_lambda_a():
    sole = _sole()
    cfg = AdmittanceConfig()
    dt = 1e-5
    adm = FootAdmittance(sole, cfg)
    mu0 = np.array([0.0, 0.0, FZ0, 0.0, 0.0, 0.0])
    target = mu0 + np.array([2.0, -1.5, 5.0, 0.002, -0.001, 0.05])
    errs = _run(adm, sole, mu0, target, "ssp", dt, 1000)
    k = np.arange(len(errs))[:, None]
    # discrete: exactly (1 + λ dt)^k, every component
    np.testing.assert_allclose(errs, errs[0] * (1 + cfg.lambda_a * dt) ** k, rtol=1e-7, atol=1e-12)
    # continuous limit: e^{λ t} at t = 10 ms within 0.5 %
    np.testing.assert_allclose(errs[-1], errs[0] * math.exp(cfg.lambda_a * 1000 * dt), rtol=5e-3)
    assert np.all(np.abs(adm.rate) < np.asarray(cfg.rate_limit))  # clamps did not bind


PAPER = -200.0  # the paper's pole (1/s): λ_a dt = −1 at 200 Hz


def test_paper_rate_is_dead_beat_at_200_hz_in_dsp():
    sole = _sole()
    adm = FootAdmittance(sole, AdmittanceConfig(lambda_a=PAPER))
    mu0 = np.array([0.0, 0.0, 0.8 * FZ0, 0.0, 0.0, 0.0])  # k_f = 0.8 in DSP
    target = np.array([3.0, 1.0, 0.85 * FZ0, 0.004, 0.003, -0.02])
    errs = _run(adm, sole, mu0, target, "dsp", 0.005, 3)
    assert np.abs(errs[1]).max() < 1e-9 * np.abs(errs[0]).max()


def test_model_mismatch_still_converges_geometrically():
    sole = _sole()
    adm = FootAdmittance(sole, AdmittanceConfig(lambda_a=PAPER))
    mu0 = np.array([0.0, 0.0, FZ0, 0.0, 0.0, 0.0])
    target = mu0 + np.array([1.0, 1.0, 5.0, 0.002, 0.002, 0.01])
    errs = _run(adm, sole, mu0, target, "ssp", 0.005, 10, gain=1.3)  # plant 30 % stiffer
    np.testing.assert_allclose(errs[10], errs[0] * (-0.3) ** 10, rtol=1e-6, atol=1e-15)


def test_directions_push_down_for_more_force_pitch_toe_down_for_cop_forward():
    sole = _sole(coupled=False)
    adm = FootAdmittance(sole)
    mu0 = np.array([0.0, 0.0, FZ0, 0.0, 0.0, 0.0])
    adm.update(mu0 + [0, 0, 10.0, 0, 0, 0], wrench_from_mu(mu0), True, "ssp", 0.005)
    assert adm.rate[2] < 0  # more force wanted: move the foot down
    adm.reset()
    adm.update(mu0 + [0, 0, 0, 0.005, 0, 0], wrench_from_mu(mu0), True, "ssp", 0.005)
    assert adm.rate[4] > 0  # CoP wanted forward: pitch the toe down (θ_y > 0)
    adm.reset()
    adm.update(mu0 + [0, 0, 0, 0, 0.005, 0], wrench_from_mu(mu0), True, "ssp", 0.005)
    assert adm.rate[3] < 0  # CoP wanted to the left: roll the left edge down (θ_x < 0)


def test_rate_and_offset_clamps_are_applied():
    cfg = AdmittanceConfig()
    sole = _sole()
    adm = FootAdmittance(sole, cfg)
    mu = np.array([0.0, 0.0, FZ0, 0.0, 0.0, 0.0])
    # an error whose unclamped response is 10x the rate limit on every axis
    wanted = 10 * np.array(cfg.rate_limit) * np.array([1, -1, -1, -1, 1, -1])  # z down: more load
    target = mu + sole.J_at(FZ0, "ssp") @ wanted / (-cfg.lambda_a)
    adm.update(target, wrench_from_mu(mu), True, "ssp", 0.005)
    np.testing.assert_allclose(np.abs(adm.rate), cfg.rate_limit, rtol=1e-15)
    for _ in range(400):  # 2 s at the rate limit saturates every offset
        off = adm.update(target, wrench_from_mu(mu), True, "ssp", 0.005)
    np.testing.assert_allclose(np.abs(off), cfg.offset_limit, rtol=1e-15)


def test_offsets_leak_back_to_zero_when_the_foot_swings():
    cfg = AdmittanceConfig(rate_limit=(10.0,) * 6)  # leak not rate-limited here
    adm = FootAdmittance(_sole(), cfg)
    adm.offset = np.array([0.01, -0.005, -0.01, 0.05, -0.03, 0.02])
    start = adm.offset.copy()
    dt, n = 0.005, 200
    for _ in range(n):
        off = adm.update(None, None, False, "ssp", dt)
    np.testing.assert_allclose(off, start * (1 - dt / cfg.leak_time_constant) ** n, rtol=1e-12)
    assert np.abs(off).max() < 1e-2 * np.abs(start).max()  # after 1 s, τ = 0.2 s


def test_leak_respects_the_rate_limit():
    cfg = AdmittanceConfig()
    adm = FootAdmittance(_sole(), cfg)
    adm.offset = np.array(cfg.offset_limit)
    adm.update(None, None, False, "ssp", 0.005)
    np.testing.assert_allclose(
        np.abs(adm.rate), np.minimum(cfg.rate_limit, np.array(cfg.offset_limit) / cfg.leak_time_constant)
    )


def test_cop_not_tracked_under_low_normal_force():
    cfg = AdmittanceConfig()
    adm = FootAdmittance(_sole(coupled=False), cfg)
    adm.offset = np.array([0.0, 0.0, 0.0, 0.1, 0.1, 0.0])
    wrench = np.array([0.0, 0.0, 2.0, 0.5, -0.5, 0.0])  # 2 N: CoP meaningless
    mu, valid = mu_from_wrench(wrench, cfg.fz_min)
    assert not valid and mu[3] == 0.0 and mu[4] == 0.0
    adm.update([0, 0, 50.0, 0.03, 0.03, 0], wrench, True, "dsp", 0.005)
    assert not adm.cop_tracked
    np.testing.assert_allclose(adm.rate[3:5], -0.1 / cfg.leak_time_constant)  # roll/pitch leak
    assert adm.rate[2] < 0  # still pushing down for the missing normal force
    assert np.all(np.isfinite(adm.offset))


def test_mu_wrench_round_trip_and_formulas():
    rng = np.random.default_rng(0)
    for _ in range(20):
        w = np.r_[rng.normal(0, 10, 2), rng.uniform(20, 400), rng.normal(0, 5, 3)]
        mu, valid = mu_from_wrench(w)
        assert valid
        assert mu[3] == pytest.approx(-w[4] / w[2]) and mu[4] == pytest.approx(w[3] / w[2])
        np.testing.assert_allclose(wrench_from_mu(mu), w, rtol=1e-12, atol=1e-12)


def test_controller_runs_both_feet_and_validates_input():
    ctl = AdmittanceController(_sole())
    mu = np.array([0.0, 0.0, FZ0, 0.0, 0.0, 0.0])
    off_R, off_L = ctl.update(mu + [0, 0, 5, 0, 0, 0], None, wrench_from_mu(mu), None, True, False, "ssp", 0.005)
    assert off_R[2] < 0 and np.all(off_L == 0)
    with pytest.raises(ValueError, match="wrench must be finite"):
        ctl.update(mu, mu, [0, 0, np.nan, 0, 0, 0], wrench_from_mu(mu), True, True, "dsp", 0.005)
    with pytest.raises(ValueError, match="phase"):
        ctl.update(mu, mu, wrench_from_mu(mu), wrench_from_mu(mu), True, True, "walk", 0.005)
    with pytest.raises(ValueError, match="lambda_a"):
        AdmittanceController(_sole(), AdmittanceConfig(lambda_a=200.0))
    with pytest.raises(ValueError, match="rate_limit"):
        AdmittanceController(_sole(), AdmittanceConfig(rate_limit=(0.1, 0.1)))


def _linear_sole_loop(sole, cfg, w_start, mu_target, phase, n):
    """The exact linear sole w = w0 − K6 δ (nonlinear in μ): returns μ errors per tick."""
    from sole_fem.model import mu_of_wrench

    K6 = sole.K6
    w0 = np.array([0.0, 0.0, sole.fz0, 0.0, 0.0, 0.0])
    delta_start = np.linalg.solve(K6, w0 - w_start)
    adm = FootAdmittance(sole, cfg)
    w = np.array(w_start, dtype=float)
    errs = [mu_target - mu_of_wrench(w)]
    for _ in range(n):
        off = adm.update(mu_target, w, True, phase, 0.005)
        w = w0 - K6 @ (delta_start + off)
        errs.append(mu_target - mu_of_wrench(w))
    return np.array(errs)


def test_paper_law_cop_loop_diverges_on_a_linear_sole_at_low_load():
    sole = _sole(coupled=False)
    cfg = AdmittanceConfig(lambda_a=PAPER, rate_limit=(10.0,) * 6, offset_limit=(1.0,) * 6)
    for fz, grows in ((80.0, True), (FZ0, False)):
        w = np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0])
        target = np.array([0.0, 0.0, fz, 0.001, 0.0, 0.0])  # move the CoP 1 mm forward
        errs = _linear_sole_loop(sole, cfg, w, target, "dsp", 4)
        if grows:  # r = 2 F_z0 / F_z = 4.8: factor −3.8 per tick
            assert abs(errs[4, 3]) > 50 * abs(errs[0, 3])
        else:  # r = 1 at the nominal load: dead beat
            assert abs(errs[1, 3]) < 1e-3 * abs(errs[0, 3])


def test_state_jacobian_is_dead_beat_on_a_linear_sole_at_any_load():
    K6 = np.diag([2.0e5, 2.0e5, 1.6e6, 1.2e3, 3.5e3, 0.6e3])
    K6[0, 4] = K6[4, 0] = -2.0e3
    K6[1, 3] = K6[3, 1] = 2.0e3
    law = {
        "paper": {"kf_min": 0.5, "kf_max": 1.5, "kf_ssp": 0.9},
        "fitted": {"kind": "power", "exponent": -1.0, "kf_min": 1e-3, "kf_max": 1e3},
    }
    sole = SoleModel.from_K6(K6, FZ0, 0.224, 0.13, 0.02, fz_law=law)  # k_f = F_z0/F_z: k_τ = 1
    cfg = AdmittanceConfig(lambda_a=PAPER, jacobian="state", rate_limit=(10.0,) * 6, offset_limit=(1.0,) * 6)
    for fz in (30.0, 80.0, FZ0, 350.0):
        cop = np.array([0.03, -0.02])
        w = np.array([2.0, -1.0, fz, cop[1] * fz, -cop[0] * fz, 0.1])
        target = np.array([3.0, 0.0, 1.1 * fz, 0.035, -0.025, 0.0])
        errs = _linear_sole_loop(sole, cfg, w, target, "fitted", 3)
        scale = np.abs(errs[0]) + 1e-12
        # first-order exact: the residual is second order (CoP = τ/F_z with F_z moving
        # 10 %: ~10 % after one tick), then it shrinks quadratically
        r1, r2, r3 = (np.max(np.abs(errs[k]) / scale) for k in (1, 2, 3))
        assert r1 < 0.15 and r2 < 2 * r1**2 + 1e-9 and r3 < 1e-4
    with pytest.raises(ValueError, match="jacobian"):
        AdmittanceConfig(jacobian="exact")


def test_default_law_on_a_linear_sole_model_converges_at_every_load():
    """A sole model without a fitted law (from the linear FEM) uses its own law k_f =
    F_z0/F_z: the CoP error then shrinks by about 1 + λ_a dt per tick at any load, where
    the paper's law diverges below F_z0/√2 (test above)."""
    sole = _sole(coupled=False)
    assert not sole.has_fitted_law
    cfg = AdmittanceConfig(rate_limit=(10.0,) * 6, offset_limit=(1.0,) * 6)
    factor = 1.0 + cfg.lambda_a * 0.005
    for fz in (30.0, 80.0, FZ0, 350.0):
        w = np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0])
        target = np.array([0.0, 0.0, fz, 0.001, 0.0, 0.0])
        errs = _linear_sole_loop(sole, cfg, w, target, "fitted", 6)
        ratios = np.abs(errs[1:, 3] / errs[:-1, 3])
        assert np.all(np.abs(ratios - factor) < 0.02), (fz, ratios)


@pytest.mark.parametrize("phase", ["ssp", "dsp"])
def test_the_euler_step_is_stable_exactly_for_lambda_a_dt_above_minus_two(phase):
    """On the model the per-tick factor is 1 + λ_a dt whatever k_f (J and the inverted J
    carry the same k_f): |1 + λ_a dt| < 1 ⇔ −2 < λ_a dt < 0, the range
    ``ControllerConfig.validate`` enforces (tests/test_config.py)."""
    sole, dt = _sole(), 0.005
    mu0 = np.array([0.0, 0.0, FZ0, 0.0, 0.0, 0.0])
    target = mu0 + np.array([0.2, -0.1, 0.5, 2e-4, -1e-4, 5e-3])
    big = (1e3,) * 6
    for g, grows in ((1.98, False), (2.02, True)):
        cfg = AdmittanceConfig(lambda_a=-g / dt, rate_limit=big, offset_limit=big)
        errs = _run(FootAdmittance(sole, cfg), sole, mu0, target, phase, dt, 50)
        np.testing.assert_allclose(errs[-1], errs[0] * (1 - g) ** 50, rtol=1e-6, atol=1e-12)
        assert (np.abs(errs[-1]).max() > np.abs(errs[0]).max()) == grows
