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


@pytest.fixture(scope="module")
def sole_model():
    """The default SoleModel (data/soles)."""
    from sole_fem.model import SoleModel

    return SoleModel.default()


@pytest.fixture(scope="module")
def bed(sole_model):
    """The default bed sole (cosim.soles.bed_sole) calibrated to ``sole_model``."""
    from cosim.soles import bed_sole

    return bed_sole(sole_model)
