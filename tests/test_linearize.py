import numpy as np
import pytest

from sole_fem.contact import SoleContact
from sole_fem.linearize import finite_difference_J, fit_fz_law, linearize
from sole_fem.material import Material
from sole_fem.mesh import box_mesh
from sole_fem.model import FZ0_DEFAULT, SoleModel

MESH = box_mesh(0.224, 0.13, 0.02, 8, 5, 2)


@pytest.fixture(scope="module")
def lin():
    sc = SoleContact(MESH, Material(), model="neo_hookean")
    return sc, linearize(sc)


def test_J_matches_finite_differences_of_the_fem(lin):
    sc, L = lin
    J_fd, Jw_fd = finite_difference_J(sc, L.delta0)
    scale = np.abs(L.J).max(axis=0)
    assert np.all(np.abs(J_fd - L.J).max(axis=0) <= 1e-6 * scale)
    assert np.abs(Jw_fd - L.J_wrench).max() <= 1e-6 * np.abs(L.J_wrench).max()


def test_signs_and_nominal_state(lin):
    _, L = lin
    J = L.J
    assert J[2, 2] < 0 and J[0, 0] < 0 and J[1, 1] < 0
    assert J[3, 4] > 0 and J[4, 3] < 0
    assert L.delta0[2] < 0 and np.allclose(L.delta0[[0, 1, 3, 4, 5]], 0, atol=1e-12)
    assert np.allclose(L.mu0, [0, 0, FZ0_DEFAULT, 0, 0, 0], atol=1e-9)
    # SoleModel accepts it (its own sign checks)
    SoleModel(length=0.224, width=0.13, thickness=0.02, fz0=FZ0_DEFAULT, K6=L.K6_t, J=J, delta0=L.delta0)
    # the plate tangent is symmetric positive definite at μ0 (no preload moment)
    K = L.K6_t
    assert np.abs(K - K.T).max() <= 1e-8 * np.abs(K).max()
    assert np.linalg.eigvalsh(0.5 * (K + K.T)).min() > 0


def test_fitted_fz_law_is_one_at_fz0(lin):
    sc, _ = lin
    law, raw = fit_fz_law(sc, ratios=(0.5, 1.0, 2.0))
    assert law["kf"][1] == pytest.approx(1.0)
    # full contact on flat ground: the torque stiffness barely depends on F_z, so the
    # CoP-coordinate stiffness dCoP/dθ = k_θ/F_z falls roughly like 1/F_z
    assert law["kf"][0] == pytest.approx(2.0, rel=0.1)
    assert law["kf"][2] == pytest.approx(0.5, rel=0.1)
    with pytest.raises(ValueError):
        fit_fz_law(sc, ratios=(0.5, 2.0))


def test_stored_fitted_law_at_held_out_loads():
    """The default sole's fitted k_f law (data/soles/default.json, nodes at 0.25 … 2
    F_z0) against fresh FEM tangents at loads between its nodes (default mesh): the
    log-log interpolation (a piecewise power law) is within 0.2 %; interpolated
    linearly in F_z the same nodes would miss by up to ~12 % (k_f ≈ F_z0/F_z is convex)."""
    from sole_fem.linearize import rotational_stiffness
    from sole_fem.stiffness import DEFAULT_MESH

    s = SoleModel.default()
    law = s.fz_law["fitted"]
    assert law["kind"] == "loglog_table"
    sc = SoleContact(box_mesh(s.length, s.width, s.thickness, *DEFAULT_MESH), Material(), model="neo_hookean")
    r0 = rotational_stiffness(sc, s.fz0)
    worst, worst_linear = 0.0, 0.0
    for ratio in (0.3, 0.375, 0.625, 1.125, 1.75):
        assert not np.any(np.isclose(ratio, law["fz_over_fz0"]))  # held out
        a = rotational_stiffness(sc, ratio * s.fz0)
        kf = 0.5 * (a[0] / r0[0] + a[1] / r0[1])
        worst = max(worst, abs(s.kf(ratio * s.fz0, "fitted") / kf - 1))
        worst_linear = max(worst_linear, abs(np.interp(ratio, law["fz_over_fz0"], law["kf"]) / kf - 1))
    assert worst < 2e-3, worst
    assert worst_linear > 0.05
