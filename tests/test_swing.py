"""walking_control.swing: the swing trajectory's boundary conditions and derivatives."""

import math

import numpy as np
import pytest

from walking_control.swing import _bump, bump, quintic, swing_trajectory


def test_quintic_is_clamped_and_exact_at_quarter_and_half():
    assert quintic(-0.1) == (0.0, 0.0, 0.0) and quintic(1.3) == (1.0, 0.0, 0.0)
    s, ds, dds = quintic(0.5)
    assert s == 0.5 and ds == 1.875 and dds == 0.0  # 30/16, and the inflection at τ = 1/2
    assert abs(quintic(0.25)[0] - 0.103515625) < 1e-15  # 10/64 − 15/256 + 6/1024


def test_swing_boundary_conditions():
    start, end, h, T = (0.0, -0.085, 0.1), (0.2, -0.1, -0.1), 0.05, 1.0
    for t, where in ((0.0, start), (T, end)):
        pos, vel, acc = swing_trajectory(start, end, h, T, t)
        np.testing.assert_allclose(pos, [where[0], where[1], 0.0, where[2]], atol=1e-15)
        np.testing.assert_allclose(vel, 0.0, atol=1e-15)
        np.testing.assert_allclose(acc, 0.0, atol=1e-15)
    pos, vel, _ = swing_trajectory(start, end, h, T, T / 2)
    assert pos[2] == pytest.approx(h, rel=1e-12)  # apex at mid-swing
    assert vel[2] == pytest.approx(0.0, abs=1e-12)
    # velocity and acceleration are the derivatives of the position
    for t in (0.1, 0.37, 0.8):
        e = 1e-6
        p1, v1, a1 = swing_trajectory(start, end, h, T, t)
        p0, v0, _ = swing_trajectory(start, end, h, T, t - e)
        p2, v2, _ = swing_trajectory(start, end, h, T, t + e)
        np.testing.assert_allclose((p2 - p0) / (2 * e), v1, atol=1e-7)
        np.testing.assert_allclose((v2 - v0) / (2 * e), a1, atol=1e-5)
    # yaw takes the short way round
    pos, *_ = swing_trajectory((0, 0, 3.1), (0, 0, -3.1), h, T, T / 2)
    assert abs(abs(pos[3]) - math.pi) < 1e-9


def test_bump_compiled_equals_plain_python_bit_for_bit():
    """The compiled profile is the interpreted one to the last bit (the online pattern's
    kernel evaluates it, the offline pattern too), and it is 64 τ³ (1 − τ)³."""
    taus = np.random.default_rng(1).random(20000).tolist() + [0.0, 0.5, 1.0, -0.1, 1.1]
    for tau in taus:
        assert bump(tau) == _bump(tau), tau
    assert bump(0.5) == (1.0, 0.0, -24.0)
    assert _bump(0.25)[1] == pytest.approx(27 / 8, rel=1e-15)
