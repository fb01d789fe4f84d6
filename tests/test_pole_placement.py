"""Pole placement of the ZMP-COM tracker: closed-form gains, static relations, discretization."""

import numpy as np
import pytest
from scipy.signal import place_poles

from walking_control.pole_placement import (
    augmented_matrices,
    characteristic_polynomial,
    closed_loop_matrix,
    discrete_closed_loop,
    discrete_pole_placement_gains,
    pole_placement_gains,
    state_matrices,
    static_gain,
)
from walking_control.zmp_com import ZmpComConfig

CFG = ZmpComConfig()
OMEGA = CFG.omega()
TP = CFG.tp
PAPER_POLES = CFG.all_poles()


def test_paper_poles_are_minus_4_minus_4_minus_3_minus_omega():
    assert PAPER_POLES[:3] == (-4.0, -4.0, -3.0)
    assert PAPER_POLES[3] == pytest.approx(-np.sqrt(9.81 / 0.78), rel=1e-12)


@pytest.mark.parametrize(
    "poles",
    [PAPER_POLES, (-4.0, -4.0, -4.0, -4.0), (-2.0 + 1.5j, -2.0 - 1.5j, -6.0, -1.0), (-1.0, -2.0, -3.0, -10.0)],
)
def test_gains_give_the_target_characteristic_polynomial(poles):
    k_r, k_i = pole_placement_gains(poles, OMEGA, TP)
    target = np.real(np.poly(poles))
    # closed-form coefficient formula and the actual matrix agree with the target
    for coeffs in (characteristic_polynomial(k_r, k_i, OMEGA, TP), np.poly(closed_loop_matrix(k_r, k_i, OMEGA, TP))):
        rel = np.abs(coeffs - target) / np.maximum(np.abs(target), 1.0)
        assert rel.max() < 1e-9
    eig = list(np.linalg.eigvals(closed_loop_matrix(k_r, k_i, OMEGA, TP)))
    # A pole of multiplicity m is perturbed by ~eps^(1/m) by rounding alone (1.1e-6 for
    # the paper's double pole at -4), but the mean of its cluster is well conditioned:
    # check the cluster mean to 1e-6 and each member to 1e-6 (simple), 1e-5 (double),
    # 1e-2 (quadruple: eps^(1/4) ~ 1e-4 relative, times the matrix norm).
    targets = np.asarray(poles, dtype=complex)
    for p in np.unique(np.round(targets, 12)):
        m = int(np.sum(np.abs(targets - p) < 1e-9))
        eig.sort(key=lambda e: abs(e - p))
        cluster, eig = np.array(eig[:m]), eig[m:]
        assert abs(cluster.mean() - p) < 1e-6
        assert np.abs(cluster - p).max() < {1: 1e-6, 2: 1e-5}.get(m, 1e-2)
    assert not eig


def test_gains_match_scipy_place_poles_for_distinct_poles():
    A, B = augmented_matrices(OMEGA, TP)
    for poles in [(-4.0, -4.5, -3.0, -OMEGA), (-1.0, -2.0, -5.0, -8.0)]:
        k_r, k_i = pole_placement_gains(poles, OMEGA, TP)
        K = place_poles(A, B, poles).gain_matrix[0]
        np.testing.assert_allclose(np.r_[k_r, k_i], K, rtol=1e-9, atol=1e-9)


def test_paper_gain_values_and_signs():
    k_r, k_i = pole_placement_gains(PAPER_POLES, OMEGA, TP)
    # COM ahead of its reference => ZMP commanded ahead: -k_r1 > 0, -k_i > 0
    np.testing.assert_allclose(k_r, [-3.26061631, -0.80103857, 0.60010354], rtol=1e-7)
    assert k_i == pytest.approx(-1.48883552, rel=1e-7)


def test_static_gain_makes_the_reference_an_equilibrium():
    A, B = state_matrices(OMEGA, TP)
    k_r, k_i = pole_placement_gains(PAPER_POLES, OMEGA, TP)
    k_l = static_gain(k_r)
    np.testing.assert_allclose(k_l - k_r, [0.0, 0.0, 1.0])
    rng = np.random.default_rng(0)
    for _ in range(5):
        c = rng.uniform(-1, 1)
        xd = np.array([c, 0.0, c])  # a static reference: COM above the ZMP, at rest
        u = k_l @ xd - k_r @ xd  # the command when x = x^d and v = 0
        np.testing.assert_allclose(A @ xd + B * u, 0.0, atol=1e-12)


def test_discrete_closed_loop_is_stable_and_near_exp_lambda_dt():
    dt = 0.005
    k_r, k_i = pole_placement_gains(PAPER_POLES, OMEGA, TP)
    z = np.linalg.eigvals(discrete_closed_loop(k_r, k_i, OMEGA, TP, dt))
    assert np.all(np.abs(z) < 1.0)
    # equivalent continuous poles log(z)/dt: each within 1.5 1/s of a target pole
    # (measured: -4.44, -3.83 +- 1.20j, -2.41 vs -4, -4, -3, -3.55; the repeated
    # pole pair is very sensitive to the half-tick delay of the zero-order hold)
    lam = np.log(z.astype(complex)) / dt
    for l in lam:
        assert np.min(np.abs(np.array(PAPER_POLES) - l)) < 1.5
    # with a 10x faster loop the shift shrinks (consistency of the discretization)
    z_fast = np.linalg.eigvals(discrete_closed_loop(k_r, k_i, OMEGA, TP, dt / 10))
    lam_fast = np.log(z_fast.astype(complex)) / (dt / 10)

    def shift(L):
        return max(np.min(np.abs(np.array(PAPER_POLES) - l)) for l in L)

    assert shift(lam_fast) < 0.5 * shift(lam)


def test_discrete_pole_placement_is_exact():
    dt = 0.005
    k_r, k_i = discrete_pole_placement_gains(PAPER_POLES, OMEGA, TP, dt)
    M = discrete_closed_loop(k_r, k_i, OMEGA, TP, dt)
    target = np.real(np.poly(np.exp(np.array(PAPER_POLES) * dt)))
    assert np.max(np.abs(np.poly(M) - target) / np.maximum(np.abs(target), 1.0)) < 1e-9
    # and the gains are close to the continuous ones (within 2 %)
    k_r0, k_i0 = pole_placement_gains(PAPER_POLES, OMEGA, TP)
    np.testing.assert_allclose(np.r_[k_r, k_i], np.r_[k_r0, k_i0], rtol=0.02)


def test_absurd_poles_are_refused_instead_of_giving_infinite_gains():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warnings either
        with pytest.raises(ValueError, match="give non-finite gains"):
            pole_placement_gains((-1e300, -2e300, -3e300, -4e300), OMEGA, TP)
    k_r, k_i = pole_placement_gains((-1e3, -2e3, -3e3, -4e3), OMEGA, TP)  # large but finite
    assert np.all(np.isfinite(k_r)) and np.isfinite(k_i)


def test_bad_poles_give_clear_errors():
    with pytest.raises(ValueError, match="negative real parts"):
        pole_placement_gains((-1, -2, -3, 0.5), OMEGA, TP)
    with pytest.raises(ValueError, match="4 numbers"):
        pole_placement_gains((-1, -2, -3), OMEGA, TP)
    with pytest.raises(ValueError, match="conjugate"):
        pole_placement_gains((-1 + 1j, -2, -3, -4), OMEGA, TP)
    with pytest.raises(ValueError, match="tp"):
        pole_placement_gains(PAPER_POLES, OMEGA, 0.0)
