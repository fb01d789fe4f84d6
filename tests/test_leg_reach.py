"""Leg reach of a plan: the ankle-to-hip distance against thigh + shank − margin."""

from types import SimpleNamespace

import numpy as np
import pytest

from walking_control.leg_reach import LegReach
from walking_control.robot_model import build_pinocchio_model, half_sitting_q


class _Still:
    """A pattern that holds one sample (COM x, y; feet (x, y, z, yaw))."""

    def __init__(self, com, right, left):
        self.s = SimpleNamespace(com=np.array(com), foot_right=np.array(right), foot_left=np.array(left))

    def sample(self, t):
        return self.s


@pytest.fixture(scope="module")
def reach():
    m = build_pinocchio_model()
    return LegReach(m, half_sitting_q(m), margin=0.01, period=0.5)


def test_leg_geometry_is_the_models(reach):
    for side in ("right", "left"):
        assert 0.5 < reach.leg_length[side] < 0.8  # thigh + shank of an HRP-4-class leg
        assert 0.05 < reach.ankle_above_sole[side] < 0.12
    assert reach.hip_from_com["right"][1] < 0 < reach.hip_from_com["left"][1]


def test_half_sitting_stance_is_reachable_and_a_far_foot_is_not(reach):
    reach.check(_Still([0.0, 0.0], [0.0, -0.085, 0.0, 0.0], [0.0, 0.085, 0.0, 0.0]), 1.0, 0.78)
    far = reach.leg_length["left"]  # one leg length ahead of the hip: out of reach
    with pytest.raises(ValueError, match="beyond leg reach.*left ankle"):
        reach.check(_Still([0.0, 0.0], [0.0, -0.085, 0.0, 0.0], [far, 0.085, 0.0, 0.0]), 1.0, 0.78)
