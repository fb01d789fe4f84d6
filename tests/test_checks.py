"""The shared input checks: values through, bad input a one-line ValueError naming it."""

import math

import numpy as np
import pytest

from sole_fem import checks


def test_positive():
    assert checks.positive("x", 2) == 2.0 and isinstance(checks.positive("x", np.float32(0.5)), float)
    for bad in (0, -1.0, math.nan, math.inf, "a", None, True):
        with pytest.raises(ValueError, match="^x must be a positive"):
            checks.positive("x", bad)
    with pytest.raises(ValueError, match=r"^sole length must be a positive finite number of metres, got -0.1$"):
        checks.positive("sole length", -0.1, "metres")


def test_number_and_its_bounds():
    assert checks.number("a", "1.5") == 1.5 and checks.number("a", 0, nonneg=True) == 0.0
    with pytest.raises(ValueError, match=r"a must be > 0, got 0.0"):
        checks.number("a", 0, positive=True)
    with pytest.raises(ValueError, match=r"a must be >= 0, got -1.0"):
        checks.number("a", -1, nonneg=True)
    for bad in (True, "x", math.nan):
        with pytest.raises(ValueError, match="^a must be"):
            checks.number("a", bad)


def test_time_step():
    assert checks.time_step(0.005) == 0.005
    with pytest.raises(ValueError, match=r"dt must be a positive finite number \(s\), got 0"):
        checks.time_step(0)
    with pytest.raises(ValueError, match=r"h must be a positive number \(s\)"):
        checks.time_step("fast", name="h")


def test_vectors_and_poses():
    assert checks.floats("p", [1, 2, 3], 3, "a point (x, y, z)") == (1.0, 2.0, 3.0)
    with pytest.raises(ValueError, match=r"p must be a point \(x, y, z\), got 2 values"):
        checks.floats("p", [1, 2], 3, "a point (x, y, z)")
    with pytest.raises(ValueError, match="p must be finite"):
        checks.floats("p", [1, 2, math.inf], 3, "a point")
    w = np.arange(6.0)
    assert checks.floats6("w", w) == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0] == checks.floats6("w", list(range(6)))
    with pytest.raises(ValueError, match="w must be a 6-vector, got 5 values"):
        checks.floats6("w", range(5))
    np.testing.assert_array_equal(checks.vec2("c", (0.1, -0.2)), [0.1, -0.2])
    with pytest.raises(ValueError, match=r"c must be a 2-vector \(x, y\) in m, got shape \(3,\)"):
        checks.vec2("c", (1, 2, 3))
    assert checks.pose3("start", (0, 1, 0.5)) == (0.0, 1.0, 0.5)
    with pytest.raises(ValueError, match=r"start must be \(x, y, yaw\) in m, m, rad, got 2 values"):
        checks.pose3("start", (0, 1))
    with pytest.raises(ValueError, match=r"start\[2\] must be finite"):
        checks.pose3("start", (0, 1, math.nan))
