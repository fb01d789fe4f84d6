"""The shared rotation helpers against their definitions."""

import math

import numpy as np

from sole_fem.geometry import rot_z, rotvec_matrix, skew, skew_rows


def test_skew_is_the_cross_product():
    rng = np.random.default_rng(0)
    v, u = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(skew(v) @ u, np.cross(v, u), rtol=0, atol=1e-15)
    V = rng.normal(size=(5, 3))
    S = skew_rows(V)
    assert S.shape == (5, 3, 3)
    for k in range(5):
        np.testing.assert_array_equal(S[k], skew(V[k]))


def test_rot_z_and_rodrigues_agree():
    a = 0.7
    R = rot_z(a)
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [math.cos(a), math.sin(a), 0.0], atol=1e-15)
    np.testing.assert_allclose(rotvec_matrix([0.0, 0.0, a]), R, atol=1e-15)
    R2 = rotvec_matrix([0.3, -0.2, 0.5])
    np.testing.assert_allclose(R2 @ R2.T, np.eye(3), atol=1e-14)
    assert abs(np.linalg.det(R2) - 1.0) < 1e-14
    np.testing.assert_array_equal(rotvec_matrix([0.0, 0.0, 0.0]), np.eye(3))
