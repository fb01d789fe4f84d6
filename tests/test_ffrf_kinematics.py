"""cosim.ffrf_sole.kinematics: Euler parameters."""

import math

import numpy as np

from cosim.ffrf_sole import ep_rotation


def test_ep_rotation_is_a_rotation():
    e = np.array([0.9, 0.1, -0.3, 0.2])
    e /= np.linalg.norm(e)
    R = ep_rotation(e)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(R), 1.0, rel_tol=1e-12)
