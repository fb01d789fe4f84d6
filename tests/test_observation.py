"""The observer's settings and output (``walking_control.observation``): bad settings are
refused with the setting's name, and the arrays read from an Observation are the slots
of its row that ``observer_kernels.SLOTS`` names."""

import numpy as np
import pytest

from walking_control.observation import Observation, ObserverConfig
from walking_control.observer_kernels import ROW, SLOTS


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"velocity_cutoff_hz": 0.0}, "velocity_cutoff_hz"),
        ({"velocity_cutoff_hz": 100.0}, "Nyquist"),  # 1 / (2 dt) at the 5 ms tick
        ({"velocity_source": "guess"}, "velocity_source"),
        ({"contact_fz_min": -1.0}, "contact_fz_min"),
        ({"sole_thickness": float("nan")}, "sole_thickness"),
        ({"dt": 0.0}, "observer.dt"),
    ],
)
def test_bad_settings_name_what_is_wrong(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ObserverConfig(**kwargs)


def test_cutoff_just_below_nyquist_is_accepted():
    assert ObserverConfig(velocity_cutoff_hz=99.9).velocity_cutoff_hz == 99.9


def test_the_arrays_read_when_asked_are_their_slots_of_the_row():
    nq = 41
    row = np.arange(ROW + nq, dtype=float)
    f = np.zeros(2)
    obs = Observation(0.0, row[ROW:], row[0:3], row[72:75], row[37:39], True, f, f, f, f, f, 0.5, row)
    for name, shape in (("comd_raw", (3,)), ("p_sole", (2, 3)), ("R_sole", (2, 3, 3)), ("anchors", (2, 3))):
        i, j = SLOTS[name]
        value = getattr(obs, name)
        assert value.shape == shape, name
        assert np.shares_memory(value, row), name
        assert value.ravel().tolist() == row[i:j].tolist(), name
