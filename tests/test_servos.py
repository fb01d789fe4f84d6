"""Joint servos: gain checks and targets interpolated over the control period."""

import numpy as np
import pytest

from cosim.servos import ServoGains, ServoTargets


def test_servo_gains_refuse_a_non_positive_full_torque_error():
    with pytest.raises(ValueError, match="full_torque_error"):
        ServoGains(full_torque_error=0.0)


def test_servo_targets_interpolate_over_the_period():
    st = ServoTargets(np.zeros(3))
    st.command(np.array([1.0, -2.0, 0.5]), t0=1.0, period=0.005)
    q, dq = st.reference(1.0025)
    np.testing.assert_allclose(q, [0.5, -1.0, 0.25])
    np.testing.assert_allclose(dq, np.array([1.0, -2.0, 0.5]) / 0.005)
    q, dq = st.reference(1.01)
    np.testing.assert_allclose(q, [1.0, -2.0, 0.5])
    np.testing.assert_allclose(dq, 0.0)
    # a new command mid-way starts from where the reference is
    st.command(np.zeros(3), t0=1.0025, period=0.005)
    np.testing.assert_allclose(st.q_prev, [0.5, -1.0, 0.25])
