"""Injected sensor faults: the command-line form, what each fault does to a reading."""

import math

import numpy as np
import pytest

from cosim.faults import FaultInjector, parse_fault
from walking_control.robot_table import JOINT_NAMES
from walking_control.sensors import SensorReadings


def _s(t, q=None):
    q = np.arange(34, dtype=float) * 0.01 if q is None else q
    return SensorReadings(
        t=t, q=q, dq=np.zeros(34), imu_rotation=np.eye(3), imu_gyro=np.zeros(3), ft_right=np.ones(6), ft_left=np.ones(6)
    )


def test_parse_and_apply():
    inj = FaultInjector(
        [
            parse_fault("ft_dropout:1.0:0.05:right"),
            parse_fault("imu_glitch:2.0:0.01::0.1"),
            parse_fault(f"encoder_stuck:3.0:inf:{JOINT_NAMES[9]}"),
        ]
    )
    assert np.all(np.isnan(inj.apply(_s(1.02)).ft_right)) and np.all(inj.apply(_s(1.02)).ft_left == 1)
    assert np.all(inj.apply(_s(1.05)).ft_right == 1)  # over after 50 ms
    R = inj.apply(_s(2.005)).imu_rotation
    assert math.acos((np.trace(R) - 1) / 2) == pytest.approx(0.1)
    first = inj.apply(_s(3.0)).q[9]
    later = inj.apply(_s(9.0, q=np.full(34, 0.7))).q
    assert later[9] == first and later[8] == 0.7
    assert inj.faults[2].to_dict()["duration"] is None


@pytest.mark.parametrize(
    "text, match",
    [
        ("ft_dropout:1.0", "expected KIND"),
        ("melt:1:1", "unknown"),
        ("ft_dropout:1:0.1:middle", "right or left"),
        ("encoder_stuck:1:1:KNEE", "joint name"),
        ("imu_glitch:1:0.1", "magnitude"),
        ("ft_dropout:x:1:right", "numbers"),
        ("ft_dropout:-1:1:right", "time >= 0"),
    ],
)
def test_bad_faults_are_one_line_errors(text, match):
    with pytest.raises(ValueError, match=match):
        parse_fault(text)
