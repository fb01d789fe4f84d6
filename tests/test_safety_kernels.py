"""walking_control.safety_kernels: the clean-readings test passes sound readings and
fails each check on its own, NaN included."""

import math

import numpy as np
import pytest

from sole_fem.geometry import rot_z
from walking_control.safety_kernels import _readings_clean, keep_size, keep_slots, readings_clean

NJ = 4
LO, HI, VMAX = -np.ones(NJ), np.ones(NJ), 2.0 * np.ones(NJ)
MID = np.concatenate((0.5 * (LO + HI), np.zeros(NJ)))
HALF = np.concatenate((0.5 * (HI - LO), VMAX))
DT = 0.005


SL = {k: slice(*v) for k, v in keep_slots(NJ).items()}


def _keep():
    """The kept readings of the previous tick: R = I, the rest zero, stuck counters at 3."""
    k = np.zeros(keep_size(NJ))
    k[SL["R"]] = np.eye(3).ravel()
    k[SL["same"]] = 3.0
    return k


def test_keep_slots_tile_the_array():
    stops = sorted(keep_slots(NJ).values())
    assert stops[0][0] == 0 and stops[-1][1] == keep_size(NJ)
    assert all(a[1] == b[0] for a, b in zip(stops, stops[1:]))


def _args(**over):
    a = {
        "t": 1.0,
        "prev_t": 0.995,
        "q": np.full(NJ, 0.2),
        "dq": np.full(NJ, 0.5),
        "q_cmd": np.full(NJ, 0.21),
        "gyro": np.array([0.0, 0.0, 2.0]),
        "R": rot_z(0.009),
        "f_right": np.array([5.0, 0.0, 200.0, 1.0, 2.0, 0.0]),
        "f_left": np.array([0.0, 5.0, 180.0, 0.0, 0.0, 0.1]),
        # the ranges, then stuck_motion, gyro_max, dt, imu_jump, fmax, pull_max
        "consts": np.concatenate((MID, HALF, [0.02, 10.0, DT, 0.0, 500.0, 5.0])),
        "keep": _keep(),
    }
    a.update(over)
    return a


def _bad(name, i, v):
    a = _args()
    x = a[name].copy()
    x[i] = v
    return {name: x}


CASES = [
    ({}, True),
    ({"t": 0.995}, False),  # time does not advance
    ({"t": math.nan}, False),
    ({"t": math.inf}, False),  # after any previous time, but not finite
    (_bad("q", 2, 1.01), False),  # beyond the upper limit
    (_bad("q", 1, math.nan), False),
    (_bad("dq", 0, -2.01), False),  # beyond the speed limit
    (_bad("q_cmd", 3, 0.23), False),  # 0.03 rad from its command: the full check decides
    ({"gyro": np.array([0.0, 0.0, 10.5])}, False),
    ({"R": 1.01 * rot_z(0.009)}, False),  # not a rotation: ‖R‖²_F = 3.06
    ({"R": rot_z(0.0101)}, False),  # turned 10.1 mrad, the gyro allows 2 rad/s · 5 ms = 10 mrad
    (_bad("f_right", 2, 600.0), False),  # |f| beyond fmax
    (_bad("f_left", 2, -6.0), False),  # pulls on the ground
    (_bad("f_left", 4, math.inf), False),  # a torque not finite
]


@pytest.mark.parametrize(("over", "clean"), CASES)
def test_each_check_fails_on_its_own_and_compiled_equals_python(over, clean):
    for fn in (readings_clean, _readings_clean):
        a = _args(**over)
        keep = a["keep"]
        assert fn(*a.values()) is clean
        # clean readings are kept for the next tick, others leave every buffer as it was
        if clean:
            np.testing.assert_array_equal(keep[SL["q"]], a["q"])
            np.testing.assert_array_equal(keep[SL["R"]].reshape(3, 3), a["R"])
            np.testing.assert_array_equal(keep[SL["gyro"]], a["gyro"])
            np.testing.assert_array_equal(keep[SL["ft"]].reshape(2, 6), [a["f_right"], a["f_left"]])
            assert not keep[SL["same"]].any()
        else:
            np.testing.assert_array_equal(keep, _keep())
