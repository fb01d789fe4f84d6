import os

os.environ.setdefault("MPLBACKEND", "Agg")


import pytest  # noqa: E402


@pytest.fixture(scope="session")
def ffrf_cfg():
    """The flexible sole's default configuration (cosim.ffrf_sole)."""
    from cosim.ffrf_sole import FFRFSoleConfig

    return FFRFSoleConfig()


@pytest.fixture(scope="session")
def ffrf_modes(ffrf_cfg):
    """The default 12 x 7 mode basis (93 modes), built once for the test session."""
    from cosim.ffrf_sole import build_modes

    return build_modes(ffrf_cfg)
