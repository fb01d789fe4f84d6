"""Sensor guard: each failure class rejected and bridged, malformed readings refused, the
config checked."""

import math

import numpy as np
import pytest

from walking_control.robot_model import build_pinocchio_model, half_sitting_joints
from walking_control.safety import FLAGS, SafetyConfig, SensorGuard
from walking_control.sensors import SensorReadings

DT = 0.005


@pytest.fixture(scope="module")
def model():
    return build_pinocchio_model()


def _reading(t, q, R=None, ft=(0.0, 0.0, 190.0, 0.0, 0.0, 0.0), gyro=(0.0, 0.0, 0.0)):
    return SensorReadings(
        t=t,
        q=np.array(q, float),
        dq=np.zeros(len(q)),
        imu_rotation=np.eye(3) if R is None else R,
        imu_gyro=np.array(gyro, float),
        ft_right=np.array(ft, float),
        ft_left=np.array(ft, float),
    )


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_clean_readings_pass_unchanged(model):
    g = SensorGuard(model, dt=DT)
    q = half_sitting_joints()
    for k in range(3):
        out, flags = g.check(_reading(k * DT, q + 1e-4 * k), q)
        assert flags == 0
    np.testing.assert_array_equal(out.q, q + 2e-4)


def test_each_bad_channel_is_rejected_and_bridged(model):
    g = SensorGuard(model, dt=DT)
    q = half_sitting_joints()
    cmd = q + 0.001
    g.check(_reading(0.0, q, ft=(1.0, 2.0, 190.0, 0.1, 0.2, 0.0)), cmd)
    bad_q = q.copy()
    bad_q[3] = np.nan
    bad_q[4] = model.upperPositionLimit[7 + 4] + 0.2  # beyond the joint limit
    s, flags = g.check(_reading(DT, bad_q, ft=(np.nan,) * 6), cmd)
    assert flags == FLAGS["encoders"] | FLAGS["ft_right"] | FLAGS["ft_left"]
    assert s.q[3] == cmd[3] and s.q[4] == cmd[4] and s.q[5] == q[5]
    np.testing.assert_array_equal(s.ft_right, [1.0, 2.0, 190.0, 0.1, 0.2, 0.0])  # the last good one
    s, flags = g.check(_reading(2 * DT, q, ft=(0.0, 0.0, 3.1 * 39 * 9.81, 0, 0, 0)), cmd)
    assert flags == FLAGS["ft_right"] | FLAGS["ft_left"]  # above 3 M g
    s, flags = g.check(_reading(3 * DT, q, ft=(0.0, 0.0, -80.0, 0, 0, 0)), cmd)
    assert flags == FLAGS["ft_right"] | FLAGS["ft_left"]  # a pull
    s, flags = g.check(_reading(3 * DT, q), cmd)  # time did not advance: everything held
    assert flags & FLAGS["time"] and s.t == pytest.approx(4 * DT)


def test_an_imu_jump_the_gyro_does_not_explain_is_replaced_by_the_gyro(model):
    g = SensorGuard(model, dt=DT)
    q = half_sitting_joints()
    w = np.array([0.4, 0.0, 0.0])
    R = np.eye(3)
    for k in range(3):
        R = _rx(0.4 * DT * k)
        s, flags = g.check(_reading(k * DT, q, R=R, gyro=w), q)
        assert flags == 0
    s, flags = g.check(_reading(3 * DT, q, R=_rx(0.4 * 3 * DT + 0.1), gyro=w), q)  # a 0.1 rad glitch
    assert flags == FLAGS["imu"]
    np.testing.assert_allclose(s.imu_rotation, _rx(0.4 * 3 * DT), atol=1e-12)  # propagated by the gyro
    s, flags = g.check(_reading(4 * DT, q, R=np.full((3, 3), np.nan), gyro=(np.inf, 0, 0)), q)
    assert flags == FLAGS["imu"] | FLAGS["gyro"] and np.all(np.isfinite(s.imu_rotation))


def test_a_stuck_encoder_is_caught_when_its_command_moves(model):
    cfg = SafetyConfig(stuck_ticks=5, stuck_motion=0.005)
    g = SensorGuard(model, cfg, dt=DT)
    q = half_sitting_joints()
    flags_seen = []
    for k in range(12):
        cmd = q.copy()
        cmd[10] += 0.002 * k  # the knee is commanded to move ...
        meas = cmd.copy()
        meas[10] = q[10]  # ... its encoder does not
        s, flags = g.check(_reading(k * DT, meas), cmd)
        flags_seen.append(flags)
    assert flags_seen[3] == 0 and flags_seen[-1] == FLAGS["encoders"]
    assert s.q[10] == pytest.approx(q[10] + 0.022)  # the command stands in for it
    # a joint standing still repeats its value without being called stuck
    g = SensorGuard(model, cfg, dt=DT)
    assert all(g.check(_reading(k * DT, q), q)[1] == 0 for k in range(20))


def test_malformed_readings_are_a_wiring_error(model):
    g = SensorGuard(model, dt=DT)
    s = _reading(0.0, half_sitting_joints()[:10])
    with pytest.raises(ValueError, match="shape"):
        g.check(s, half_sitting_joints())


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"hold_time": 0.0}, "hold_time"),
        ({"stuck_ticks": 0}, "stuck_ticks"),
        ({"force_factor": float("nan")}, "force_factor"),
    ],
)
def test_bad_safety_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SafetyConfig(**kwargs)


def test_an_infinite_time_after_clean_readings_is_bridged(model):
    """A time reading of +inf comes after any previous one but is not finite: rejected
    (the clean-readings kernel too), replaced by the previous t + dt."""
    g = SensorGuard(model, dt=DT)
    q = half_sitting_joints()
    for k in range(3):
        assert g.check(_reading(k * DT, q), q)[1] == 0
    s, flags = g.check(_reading(math.inf, q), q)
    assert flags & FLAGS["time"]
    assert s.t == pytest.approx(3 * DT, abs=1e-15)
