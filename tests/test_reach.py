"""walking_control.reach: the leg-reach limits of one footstep."""

import math

import pytest

from walking_control.reach import MAX_RELATIVE_YAW, MAX_STEP, check_reach, wrap_angle


def test_reach_limits():
    stance = (0.0, 0.085, 0.0)
    check_reach("ok", "right", (0.2, -0.085, 0.0), (0.0, -0.085, 0.0), stance)  # a normal step
    with pytest.raises(ValueError, match=f"leg reach of {MAX_STEP} m"):
        check_reach("long", "right", (0.4, -0.085, 0.0), (0.0, -0.085, 0.0), stance)
    with pytest.raises(ValueError, match=r"width must be in \[0.1, 0.35\] m"):
        check_reach("crossed", "right", (0.0, 0.2, 0.0), (0.0, -0.085, 0.0), stance)
    with pytest.raises(ValueError, match=f"{MAX_RELATIVE_YAW} rad"):
        check_reach("twisted", "right", (0.0, -0.085, 0.7), (0.0, -0.085, 0.0), stance)


def test_wrap_angle():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-0.1) == pytest.approx(-0.1) and wrap_angle(math.pi) == pytest.approx(-math.pi)
