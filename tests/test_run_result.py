"""One tick of ground truth and sensors as flat rows; a run's summary."""

import numpy as np

from cosim.logs import stack_rows
from cosim.run_result import sensor_row, truth_row


def test_truth_row_flattens_the_simulators_per_foot_dicts():
    gt = {
        "t": 0.5,
        "com": np.array([0.0, 0.0, 0.78]),
        "non_sole_bodies": [],
        "right": {"sole_pos": np.zeros(3), "force": np.array([0.0, 0.0, 190.0])},
        "left": {"sole_pos": np.ones(3), "cop": np.array([0.0, 0.085, 0.0])},
    }
    row = truth_row(gt)
    assert set(row) == {"t", "com", "non_sole_bodies", "right.sole_pos", "right.force", "left.sole_pos", "left.cop"}
    assert row["right.force"][2] == 190.0 and row["left.cop"][1] == 0.085


def test_rows_stack_to_per_tick_arrays_without_the_ragged_ones():
    rows = [
        truth_row({"t": 0.005 * k, "non_sole_bodies": ["r_foot"] * k, "right": {"force": np.full(3, k)}})
        for k in range(3)
    ]
    s = stack_rows(rows)
    assert set(s) == {"t", "right.force"}  # the names list changes length: not a signal
    assert s["right.force"].shape == (3, 3) and s["right.force"][2, 0] == 2.0


def test_sensor_row():
    from types import SimpleNamespace

    s = SimpleNamespace(
        t=0.1,
        q=[0.0] * 34,
        dq=[0.0] * 34,
        imu_rotation=np.eye(3),
        imu_gyro=[0.0, 0.0, 0.1],
        ft_right=[0.0] * 6,
        ft_left=[1.0] * 6,
    )
    row = sensor_row(s)
    assert row["t"] == 0.1 and row["q"].shape == (34,) and row["ft_left"].sum() == 6.0
