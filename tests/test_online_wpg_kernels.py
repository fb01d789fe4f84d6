"""walking_control.online_wpg_kernels: the compiled preview tick equals the numpy
formulas of the preview law, the reference held at its last row beyond its end."""

import numpy as np
import pytest

from walking_control.online_wpg_kernels import (
    _swing_foot,
    cart_step,
    preview_jerk,
    preview_tick,
    sample_between,
    swing_foot,
)
from walking_control.preview import cart_table, preview_gains

DT, ZC, G = 0.005, 0.78, 9.81
A, B, C = cart_table(DT, ZC, G)
G_I, G_X, G_P = preview_gains(DT, ZC, G, 320, 1.0, 1e-6)
RNG = np.random.default_rng(7)
REF = np.cumsum(RNG.normal(0.0, 1e-3, (400, 2)), axis=0)
X = RNG.normal(0.0, 0.1, (3, 2))
U = np.array([0.3, -0.2])
E0 = np.array([0.01, -0.004])


def test_cart_step_is_a_x_plus_b_u():
    np.testing.assert_allclose(cart_step(A, B, X, U), A @ X + np.outer(B, U), rtol=0, atol=1e-15)


@pytest.mark.parametrize("i", [0, 50, 79, 200, 399])  # from i = 80 the window passes the end
def test_preview_jerk_is_the_preview_law(i):
    win = np.array([REF[min(i + 1 + k, len(REF) - 1)] for k in range(len(G_P))])
    err = E0 + (C @ X - REF[i])
    u = -G_I * err - G_X @ X - G_P @ win
    e_k, u_k = preview_jerk(X, E0, C, REF, i, G_I, G_X, G_P)
    np.testing.assert_allclose(e_k, err, rtol=0, atol=1e-15)
    np.testing.assert_allclose(u_k, u, rtol=1e-12, atol=1e-12)
    assert abs(u[0]) > 1e-3  # a jerk that would show a wrong window


def test_preview_tick_is_the_cart_step_then_the_jerk():
    x1, e1, u1 = preview_tick(A, B, X, U, E0, C, REF, 120, G_I, G_X, G_P)
    x_want = cart_step(A, B, X, U)
    e_want, u_want = preview_jerk(x_want, E0, C, REF, 120, G_I, G_X, G_P)
    assert np.array_equal(x1, x_want) and np.array_equal(e1, e_want) and np.array_equal(u1, u_want)
    assert not np.array_equal(x1, X)


def test_preview_advance_is_preview_tick_in_place():
    """The pattern's in-place tick: err_before takes the old sum, (x, err, u) the tick's
    values, the same floats as ``preview_tick`` (compiled and plain Python alike)."""
    from walking_control.online_wpg_kernels import _preview_advance, preview_advance

    x1, e1, u1 = preview_tick(A, B, X, U, E0, C, REF, 120, G_I, G_X, G_P)
    law = np.vstack([A, B, C, G_X])  # the packed law: rows A (3), B, C, G_x
    for fn in (preview_advance, _preview_advance):
        state = np.vstack([X, U, np.full(2, np.nan), E0])  # x (3 rows), u, e_{k-1}, e_k
        fn(law, state, REF, 120, G_I, G_P)
        x, u, before, err = state[0:3], state[3], state[4], state[5]
        assert np.array_equal(before, E0)
        assert np.array_equal(x, x1) and np.array_equal(err, e1) and np.array_equal(u, u1)


@pytest.mark.parametrize("s", [0.0, 0.0013, DT])
def test_sample_between_is_the_cart_model_over_s(s):
    # the cart-table model sampled at s integrates the held jerk exactly
    A_s, B_s, _ = cart_table(s, ZC, G)
    ends = np.array([0.1, -0.2, 0.3, 0.05])
    out = np.empty(8)
    z = sample_between(X, U, s, 0.25, ends, out)
    np.testing.assert_allclose(out[0:6].reshape(3, 2), A_s @ X + np.outer(B_s, U), rtol=0, atol=1e-15)
    assert z == (out[6], out[7])
    q = 0.103515625  # the quintic transfer's 10 τ³ − 15 τ⁴ + 6 τ⁵ at τ = 1/4
    np.testing.assert_allclose(out[6:8], (1 - q) * ends[:2] + q * ends[2:], rtol=0, atol=1e-15)
    for tau, z_want in ((1.0, ends[2:]), (1.7, ends[2:]), (0.0, ends[:2]), (-0.2, ends[:2])):  # clamped
        sample_between(X, U, s, tau, ends, out)
        np.testing.assert_allclose(out[6:8], z_want, rtol=0, atol=1e-15)


@pytest.mark.parametrize("fn", [swing_foot, _swing_foot])  # compiled and plain Python
def test_swing_foot_is_the_quintic_plus_the_bump(fn):
    """pose p0 + s(τ) d + h b(τ) ẑ and rate (s'(τ) d + h b'(τ) ẑ) / T, clamped at both ends."""
    p0, d, h, T = np.array([0.1, -0.09, 0.02, 0.3]), np.array([0.2, 0.01, -0.01, 0.4]), 0.05, 0.8
    consts = np.concatenate((p0, d, [h, T]))
    out = np.empty(8)
    fn(0.5, consts, out)  # mid-swing: s = 1/2, s' = 15/8, b = 1, b' = 0
    np.testing.assert_allclose(out[0:4], p0 + 0.5 * d + [0, 0, h, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(out[4:8], 15 / 8 * d / T, rtol=0, atol=1e-15)
    fn(0.25, consts, out)  # b' = 192 τ² (1 − τ)² (1 − 2τ) = 27/8 at τ = 1/4
    assert out[6] == pytest.approx((30 * 0.25**2 * 0.75**2 * d[2] + h * 27 / 8) / T, rel=1e-14)
    for tau, want in ((0.0, p0), (-0.3, p0), (1.0, p0 + d), (1.4, p0 + d)):
        fn(tau, consts, out)
        np.testing.assert_allclose(out[0:4], want, rtol=0, atol=1e-15)
        assert not out[4:8].any()
