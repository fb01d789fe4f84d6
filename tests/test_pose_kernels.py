"""walking_control.pose_kernels: the compiled foot target equals Pinocchio's
SE3(R_z(yaw), p_ref) * SE3(exp3(θ), p), on both sides of exp3's series threshold."""

import numpy as np
import pinocchio as pin
import pytest

from sole_fem.geometry import rot_z
from walking_control.pose_kernels import _foot_pose, _log3, _log6, foot_pose, log3, log6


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


@pytest.mark.parametrize("kernels", [(log3, log6), (_log3, _log6)])
def test_logarithms_equal_pinocchio_up_to_a_quarter_turn(kernels):
    k3, k6 = kernels
    rng = np.random.default_rng(3)
    for scale in (0.0, 1e-7, 1e-3, 0.3, 0.8):
        for _ in range(40):
            R, p = pin.exp3(rng.normal(size=3) * scale), rng.normal(size=3)
            if np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)) > np.pi / 2:
                continue
            w, v = np.empty(3), np.empty(6)
            ok, theta = k3(R, w)
            assert ok and theta <= np.pi / 2
            np.testing.assert_allclose(w, pin.log3(R), rtol=0.0, atol=1e-15)
            assert k6(R, p, v)
            np.testing.assert_allclose(v, pin.log6(pin.SE3(R, p)).vector, rtol=0.0, atol=1e-14)


def test_logarithms_leave_rotations_beyond_a_quarter_turn_to_pinocchio():
    R = pin.exp3(np.array([0.0, 2.0, 0.0]))
    w, v = np.full(3, 7.0), np.full(6, 7.0)
    assert not log3(R, w)[0] and not log6(R, np.ones(3), v)
    assert (w == 7.0).all() and (v == 7.0).all()


@pytest.mark.parametrize("kernel", ["compose", "_compose"])  # compiled and plain Python
def test_compose_equals_the_pinocchio_product(kernel):
    import walking_control.pose_kernels as pk

    rng = np.random.default_rng(9)
    for _ in range(50):
        A = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        B = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        out = np.full((4, 4), np.nan)
        getattr(pk, kernel)(A.homogeneous, B.homogeneous, out)
        np.testing.assert_allclose(out, (A * B).homogeneous, rtol=0.0, atol=1e-15)
        assert out[3].tolist() == [0.0, 0.0, 0.0, 1.0]


@pytest.mark.parametrize("kernel", ["feet_targets", "_feet_targets"])  # compiled and plain Python
@pytest.mark.parametrize("mask", [0, 1, 2, 3])
def test_feet_targets_are_foot_pose_then_compose_per_foot(kernel, mask):
    """Both feet in one call equal foot_pose (with the last row [0 0 0 1]) of each foot,
    composed with its H where the mask says so, bit for bit."""
    import walking_control.pose_kernels as pk

    rng = np.random.default_rng(11)
    feet, offs = rng.normal(size=(2, 4)), rng.normal(size=(2, 6)) * 0.1
    H = np.stack([pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3)).homogeneous for _ in range(2)])
    out = np.full((2, 4, 4), np.nan)
    getattr(pk, kernel)(feet[0], feet[1], offs[0], offs[1], H, mask, out)
    for i in range(2):
        X = np.empty((4, 4))
        foot_pose(feet[i], offs[i], X[:3])
        X[3] = [0.0, 0.0, 0.0, 1.0]
        if mask & (1 << i):
            Y = np.empty((4, 4))
            pk.compose(H[i], X, Y)
            X = Y
        assert out[i].tolist() == X.tolist()
