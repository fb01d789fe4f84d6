"""cosim.ffrf_sole.config: the flexible sole's parameters are validated."""

import pytest

from cosim.ffrf_sole import FFRFSoleConfig


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"patches": (6, 4)}, "coarser than max_pitch"),
        ({"patches": (0, 4)}, "integers"),
        ({"friction": -0.1}, "friction"),
        ({"nu": 0.5}, "Poisson"),
        ({"mesh": (23, 13)}, "mesh"),
        ({"patches": (30, 7)}, "finer than the bottom nodes"),
    ],
)
def test_bad_config_is_a_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FFRFSoleConfig(**kwargs)
