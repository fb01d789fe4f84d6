"""walking_control.observer_kernels: ``prepare`` flags non-finite readings and anchors,
converts the base orientation as Eigen does (pinocchio.Quaternion) and weighs the
anchors by the measured F_z."""

import numpy as np
import pinocchio as pin
import pytest

from walking_control.observer_kernels import ROW, SLOTS, foot_forces, prepare


def _args(R, ftR=None, ftL=None, aR=None, anchored=(True, True), w=0.5):
    nj = 4
    out, q, om, v = np.empty(ROW), np.empty(7 + nj), np.empty(3), np.zeros(6 + nj)
    X_ft = np.zeros((2, 3, 4))
    X_ft[:, :, :3] = np.eye(3)
    X_ft[:, 2, 3] = -0.1  # the sole 0.1 m below the sensor
    ftR = np.array([0.0, 0.0, 300.0, 1.0, 2.0, 0.0]) if ftR is None else ftR
    ftL = np.array([0.0, 0.0, 100.0, 0.0, 0.0, 0.0]) if ftL is None else ftL
    aR = np.zeros(3) if aR is None else aR
    gyro = np.array([0.1, -0.2, 0.3])
    dq = np.arange(nj, dtype=float) * 0.1 + 0.5
    args = (out, q, np.arange(nj, dtype=float), R, R, ftR, ftL, dq, gyro, aR, np.zeros(3), X_ft)
    return args + (anchored[0], anchored[1], w, 10.0, om, v), out, q, om, gyro


@pytest.mark.parametrize("seed", range(6))
def test_quaternion_and_angular_velocity(seed):
    rng = np.random.default_rng(seed)
    R = pin.exp3(rng.normal(size=3) * (0.05 if seed % 2 else 3.0))
    args, out, q, om, gyro = _args(R)
    code, w = prepare(*args)
    assert code == 0
    np.testing.assert_allclose(q[3:7], pin.Quaternion(R).coeffs(), rtol=0.0, atol=1e-15)
    assert np.array_equal(q[:3], np.zeros(3)) and np.array_equal(q[7:], np.arange(4.0))
    np.testing.assert_allclose(om, R @ gyro, rtol=0.0, atol=1e-15)
    v = args[-1]  # the kinematic pass's velocity: base at rest, the joints' rates
    assert v[:6].tolist() == [0.0] * 6 and v[6:].tolist() == args[7].tolist()


def test_wrenches_and_anchor_weight():
    args, out, *_ = _args(np.eye(3))
    code, w = prepare(*args)
    a, b = SLOTS["fz"]
    assert code == 0 and w == pytest.approx(0.75)
    assert out[a:b].tolist() == [300.0, 100.0]
    # τ at the sole, 0.1 m below the sensor: τ + p × f with p = (0, 0, -0.1), f = F_z ẑ
    np.testing.assert_allclose(out[42:48], [0.0, 0.0, 300.0, 1.0, 2.0, 0.0])
    # an unanchored foot gets no weight; both unloaded keep the last weight
    assert prepare(*_args(np.eye(3), anchored=(True, False))[0])[1] == 1.0
    low = np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    assert prepare(*_args(np.eye(3), ftR=low, ftL=low, w=0.3)[0])[1] == 0.3


def test_non_finite_readings_and_anchors_are_flagged():
    bad = np.array([0.0, 0.0, np.nan, 0.0, 0.0, 0.0])
    assert prepare(*_args(np.eye(3), ftL=bad)[0])[0] == 1
    assert prepare(*_args(np.eye(3), aR=np.array([0.0, np.inf, 0.0]))[0])[0] == 2
    R = np.eye(3)
    R[1, 2] = np.nan
    assert prepare(*_args(R)[0])[0] == 1


def test_foot_forces_are_the_sole_frame_normal_forces():
    X_ft = np.zeros((2, 3, 4))
    X_ft[0, :, :3] = np.eye(3)
    X_ft[1, :, :3] = pin.exp3(np.array([0.0, 0.3, 0.0]))  # a tilted sensor
    ft = np.array([10.0, 0.0, 200.0, 1.0, 0.0, 0.0])
    fz_R, fz_L = foot_forces(X_ft, ft, ft)
    assert fz_R == 200.0 and fz_L == pytest.approx((X_ft[1, :, :3] @ ft[:3])[2])
