"""walking_control.observer_kernels: ``prepare`` flags non-finite readings, converts the
base orientation as Eigen does (pinocchio.Quaternion) and moves the wrenches to the
soles; ``anchor_weight`` weighs the anchors by the measured F_z."""

import numpy as np
import pinocchio as pin
import pytest

from walking_control.observer_kernels import ROW, SLOTS, STATE, anchor_weight, foot_forces, prepare


def _args(R, ftR=None, ftL=None):
    nj = 4
    out, state, v = np.empty(ROW + 7 + nj), np.zeros(STATE), np.zeros(6 + nj)
    q, om = out[ROW:], state[7:10]  # the configuration after the row; ω in the state
    X_ft = np.zeros((2, 3, 4))
    X_ft[:, :, :3] = np.eye(3)
    X_ft[:, 2, 3] = -0.1  # the sole 0.1 m below the sensor
    ftR = np.array([0.0, 0.0, 300.0, 1.0, 2.0, 0.0]) if ftR is None else ftR
    ftL = np.array([0.0, 0.0, 100.0, 0.0, 0.0, 0.0]) if ftL is None else ftL
    gyro = np.array([0.1, -0.2, 0.3])
    dq = np.arange(nj, dtype=float) * 0.1 + 0.5
    args = (out, np.arange(nj, dtype=float), R, R, ftR, ftL, dq, gyro, X_ft)
    return args + (state, v), out, q, om, gyro


@pytest.mark.parametrize("seed", range(6))
def test_quaternion_and_angular_velocity(seed):
    rng = np.random.default_rng(seed)
    R = pin.exp3(rng.normal(size=3) * (0.05 if seed % 2 else 3.0))
    args, out, q, om, gyro = _args(R)
    code, _, _ = prepare(*args)
    assert code == 0
    np.testing.assert_allclose(q[3:7], pin.Quaternion(R).coeffs(), rtol=0.0, atol=1e-15)
    assert np.array_equal(q[:3], np.zeros(3)) and np.array_equal(q[7:], np.arange(4.0))
    np.testing.assert_allclose(om, R @ gyro, rtol=0.0, atol=1e-15)
    v = args[-1]  # the kinematic pass's velocity: base at rest, the joints' rates
    assert v[:6].tolist() == [0.0] * 6 and v[6:].tolist() == args[6].tolist()


def test_wrenches_and_normal_forces():
    args, out, *_ = _args(np.eye(3))
    code, fz_R, fz_L = prepare(*args)
    a, b = SLOTS["fz"]
    assert code == 0 and (fz_R, fz_L) == (300.0, 100.0)
    assert out[a:b].tolist() == [300.0, 100.0]
    # τ at the sole, 0.1 m below the sensor: τ + p × f with p = (0, 0, -0.1), f = F_z ẑ
    np.testing.assert_allclose(out[42:48], [0.0, 0.0, 300.0, 1.0, 2.0, 0.0])


def test_anchor_weight():
    assert anchor_weight(300.0, 100.0, True, True, 0.5, 10.0) == pytest.approx(0.75)
    assert anchor_weight(300.0, -50.0, True, True, 0.5, 10.0) == 1.0  # a pull counts as 0
    # an unanchored foot gets no weight, whatever its force
    assert anchor_weight(300.0, 100.0, True, False, 0.5, 10.0) == 1.0
    assert anchor_weight(300.0, 100.0, False, True, 0.5, 10.0) == 0.0
    assert anchor_weight(1.0, 1.0, False, True, 0.5, 10.0) == 0.0
    # both anchored feet unloaded (below 2 fz_min together) keep the last weight
    assert anchor_weight(5.0, 5.0, True, True, 0.3, 10.0) == 0.3
    assert anchor_weight(300.0, 100.0, False, False, 0.3, 10.0) == 0.3


def test_non_finite_readings_are_flagged():
    bad = np.array([0.0, 0.0, np.nan, 0.0, 0.0, 0.0])
    assert prepare(*_args(np.eye(3), ftL=bad)[0])[0] == 1
    R = np.eye(3)
    R[1, 2] = np.nan
    assert prepare(*_args(R)[0])[0] == 1
    assert prepare(*_args(np.eye(3))[0])[0] == 0


def test_foot_forces_are_the_sole_frame_normal_forces():
    X_ft = np.zeros((2, 3, 4))
    X_ft[0, :, :3] = np.eye(3)
    X_ft[1, :, :3] = pin.exp3(np.array([0.0, 0.3, 0.0]))  # a tilted sensor
    ft = np.array([10.0, 0.0, 200.0, 1.0, 0.0, 0.0])
    fz_R, fz_L = foot_forces(X_ft, ft, ft)
    assert fz_R == 200.0 and fz_L == pytest.approx((X_ft[1, :, :3] @ ft[:3])[2])
