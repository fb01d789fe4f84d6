import numpy as np
import pytest

from sole_fem.convergence import family_divisions, max_relative_change, plot_study, run_study
from sole_fem.stiffness import DEFAULT_MESH, DEFAULT_SIZE


@pytest.fixture(scope="module")
def study():
    return run_study(levels=range(1, 6))


def test_default_mesh_is_level_4_of_the_family():
    assert family_divisions(4, DEFAULT_SIZE) == DEFAULT_MESH


def test_K6_converges_from_above_and_default_changes_less_than_1_percent(study):
    diag = np.array([np.diag(k) for k in study.K6])
    # a conforming displacement FEM is too stiff; refining lowers every diagonal entry
    assert np.all(np.diff(diag, axis=0) < 0)
    ch = np.array(study.change_to_next)
    assert np.all(np.diff(ch[:3]) < 0)  # the changes shrink with refinement
    i = study.levels.index(4)
    assert ch[i] < 0.01 and study.change_to_finest[i] < 0.01
    assert ch[0] > 0.01  # the coarsest mesh is not converged: the criterion can fail
    assert study.chosen is not None and study.chosen <= 4


def test_max_relative_change_ignores_round_off_entries():
    K = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    K2 = K.copy()
    K2[0, 1] = K2[1, 0] = 1e-12  # round-off: not significant
    assert max_relative_change(K2, K) == 0.0
    K3 = K * 1.02
    assert max_relative_change(K3, K) == pytest.approx(0.02)


def test_plot_is_written(tmp_path, study):
    out = plot_study(study, tmp_path / "conv.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [f.name for f in tmp_path.iterdir()] == ["conv.png"]


def test_bad_levels():
    with pytest.raises(ValueError, match="levels"):
        run_study(levels=[3])
    with pytest.raises(ValueError, match="level"):
        family_divisions(0, DEFAULT_SIZE)
