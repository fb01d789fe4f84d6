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


@pytest.fixture(scope="session")
def ffrf_state():
    """``state(modes, z)``: a flexible sole's coordinates (q, q_t) at height z [m],
    slightly tilted, with small random modal coordinates, at rest."""
    import numpy as np

    def state(modes, z=0.0199):
        rng = np.random.default_rng(3)
        q = np.zeros(7 + modes.n_modes)
        q[:3] = [0.001, -0.002, z]
        e = np.array([1.0, 0.01, -0.02, 0.005])
        q[3:7] = e / np.linalg.norm(e)
        q[7:] = 1e-6 * rng.standard_normal(modes.n_modes)
        qt = np.zeros_like(q)
        return q, qt

    return state


@pytest.fixture(scope="session")
def summary_keys():
    """Keys every walk's summary (summary.json, ``softsole walk --json``) holds."""
    return (
        "success",
        "fell",
        "com_rms_error_m",
        "zmp_rms_error_m",
        "max_zmp_outside_support_m",
        "sim_time_s",
        "wall_time_s",
        "rtf",
    )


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


@pytest.fixture
def refuses_out_file(tmp_path, capsys):
    """``check(main, *args)``: a study's ``main(["--out", FILE, *args])`` with ``FILE``
    an existing file exits 2 with the one-line reason, prints nothing on stdout (no
    work started) and leaves the file as it was."""

    def check(main, *args):
        f = tmp_path / "taken"
        f.write_text("x")
        with pytest.raises(SystemExit) as e:
            main(["--out", str(f), *args])
        assert e.value.code == 2
        err = capsys.readouterr()
        assert "is an existing file; allowed: a folder" in err.err and err.out == ""
        assert f.read_text() == "x"

    return check
