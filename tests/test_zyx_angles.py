"""Z-Y-X base angles: rotation, its inverse and the rate map."""

import numpy as np

from cosim.zyx_angles import angular_rate_map, rotation_zyx, zyx_from_rotation


def test_zyx_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(20):
        a = rng.uniform([-3, -1.4, -3], [3, 1.4, 3])
        R = rotation_zyx(*a)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(zyx_from_rotation(R), a, atol=1e-10)
        # omega = E @ rates, checked by finite differences of R
        rates = rng.normal(size=3)
        h = 1e-6
        dR = (rotation_zyx(*(a + h * rates)) - rotation_zyx(*(a - h * rates))) / (2 * h)
        W = dR @ R.T
        omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(omega, angular_rate_map(a[0], a[1]) @ rates, atol=1e-6)
