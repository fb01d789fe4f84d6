"""Sides and phases are checked at the boundary with a one-line error."""

import pytest

from sole_fem.gait import PHASES, SIDES, check_phase, check_side, other_side


def test_sides_and_phases():
    assert SIDES == ("right", "left") and PHASES == ("ssp", "dsp")
    assert check_side("foot", "left") == "left" and check_phase("phase", "ssp") == "ssp"
    assert other_side("right") == "left" and other_side("left") == "right"
    with pytest.raises(ValueError, match=r"^foot must be one of \('right', 'left'\), got 'R'$"):
        check_side("foot", "R")
    with pytest.raises(ValueError, match=r"^push_phase must be one of \('ssp', 'dsp'\), got 'swing'$"):
        check_phase("push_phase", "swing")
