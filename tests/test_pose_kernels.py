"""walking_control.pose_kernels: the compiled foot target equals Pinocchio's
SE3(R_z(yaw), p_ref) * SE3(exp3(θ), p), on both sides of exp3's series threshold."""

import numpy as np
import pinocchio as pin
import pytest

from sole_fem.geometry import rot_z
from walking_control.pose_kernels import _foot_pose, foot_pose


@pytest.mark.parametrize("kernel", [foot_pose, _foot_pose])
@pytest.mark.parametrize("scale", [0.0, 1e-6, 1e-2, 1.0, 3.0])
def test_foot_pose_equals_the_pinocchio_composition(kernel, scale):
    rng = np.random.default_rng(7)
    for _ in range(50):
        foot = rng.normal(size=4)
        off = rng.normal(size=6) * scale
        want = pin.SE3(rot_z(foot[3]), foot[:3]) * pin.SE3(pin.exp3(off[3:]), off[:3])
        out = np.empty((3, 4))
        kernel(foot, off, out)
        np.testing.assert_allclose(out, want.homogeneous[:3], rtol=0.0, atol=1e-15)


def test_no_offset_is_the_reference_pose_exactly():
    foot = np.array([0.3, -0.1, 0.02, 0.7])
    out = np.empty((3, 4))
    foot_pose(foot, np.zeros(6), out)
    assert np.array_equal(out[:, :3], rot_z(0.7))
    assert np.array_equal(out[:, 3], foot[:3])
