import numpy as np
import pytest

from sole_fem.calibration import calibrate_grid, grid_points, grid_stiffness6
from sole_fem.model import GRAVITY, SoleModel


@pytest.fixture(scope="module")
def sole():
    return SoleModel.default()


def test_default_grid_matches_K6_diagonal_within_5_percent(sole):
    g = calibrate_grid(sole)
    assert (g.nx, g.ny) == (12, 7)
    assert max(g.pitch) <= 0.020
    err = g.diagonal_errors()
    assert np.all(np.abs(err) < 0.05), err
    # z, roll, pitch and yaw are matched exactly by construction; x and y share one
    # isotropic tangential stiffness, so each misses by half their relative difference
    np.testing.assert_allclose(err[2:], 0.0, atol=1e-9)
    half_diff = 0.5 * abs(sole.K6[0, 0] - sole.K6[1, 1])
    assert abs(err[0]) == pytest.approx(half_diff / sole.K6[0, 0], rel=1e-9)
    assert np.all(g.k_n > 0) and np.all(g.k_t > 0)


def test_uniform_grid_would_not_do(sole):
    """Why the weights are non-uniform: equal springs miss the roll stiffness by > 5 %."""
    P = grid_points(sole.length, sole.width, sole.thickness, 12, 7)
    K = grid_stiffness6(P, sole.K6[2, 2] / len(P), 0.5 * (sole.K6[0, 0] + sole.K6[1, 1]) / len(P))
    err = np.diag(K) / np.diag(sole.K6) - 1
    assert abs(err[3]) > 0.05


@pytest.mark.parametrize("nx, ny", [(3, 3), (8, 5), (20, 12)])
def test_other_grids_also_calibrate(sole, nx, ny):
    g = calibrate_grid(sole, nx, ny)
    assert len(g.points) == nx * ny
    assert np.all(np.abs(g.diagonal_errors()) < 0.05)


def test_points_are_at_the_foam_bottom_in_the_sole_frame(sole):
    g = calibrate_grid(sole)
    np.testing.assert_allclose(g.points[:, 2], -sole.thickness)
    np.testing.assert_allclose(g.points[:, :2].mean(axis=0), 0.0, atol=1e-15)
    assert np.all(np.abs(g.points[:, 0]) < sole.length / 2)
    assert np.all(np.abs(g.points[:, 1]) < sole.width / 2)


def test_grid_stiffness6_matches_energy_of_a_rigid_motion():
    rng = np.random.default_rng(3)
    P = rng.uniform(-0.1, 0.1, size=(10, 3))
    kn, kt = rng.uniform(1e3, 2e3, 10), rng.uniform(1e2, 5e2, 10)
    K = grid_stiffness6(P, kn, kt)
    q = rng.normal(size=6) * 1e-3
    u = q[:3] + np.cross(q[3:], P)
    energy = 0.5 * np.sum(kt * (u[:, 0] ** 2 + u[:, 1] ** 2) + kn * u[:, 2] ** 2)
    assert 0.5 * q @ K @ q == pytest.approx(energy, rel=1e-12)


def test_damping_is_stiffness_proportional_with_the_chosen_ratio(sole):
    g = calibrate_grid(sole, damping_ratio=0.1)
    np.testing.assert_allclose(g.d_n, g.tau * g.k_n)
    np.testing.assert_allclose(g.d_t, g.tau * g.k_t)
    # nominal vertical mode: mass F_z0/g on Σk_n with damping Σd_n has ζ = 0.1
    m = sole.fz0 / GRAVITY
    zeta = g.d_n.sum() / (2 * np.sqrt(g.k_n.sum() * m))
    assert zeta == pytest.approx(0.1, rel=1e-12)
    np.testing.assert_allclose(g.damping6(), g.tau * g.stiffness6(), rtol=1e-12, atol=1e-12)


def test_raw_K6_and_bad_inputs(sole):
    g = calibrate_grid(sole.K6, 12, 7, length=0.224, width=0.13, thickness=0.02)
    np.testing.assert_allclose(g.k_n, calibrate_grid(sole).k_n)
    with pytest.raises(ValueError, match="length, width and thickness"):
        calibrate_grid(sole.K6)
    with pytest.raises(ValueError, match="≥ 3"):
        calibrate_grid(sole, 2, 7)
    with pytest.raises(ValueError, match="damping_ratio"):
        calibrate_grid(sole, damping_ratio=1.5)
    with pytest.raises(ValueError, match="6×6"):
        calibrate_grid(np.eye(3), length=1, width=1, thickness=0.1)


def test_loss_factor_is_the_standard_linear_solid_and_covers_the_rocking_band(sole):
    """η(ω) = Im/Re of k [1 + iωτ + β iωτ_m / (1 + iωτ_m)] (spring ∥ damper ∥ Maxwell
    arm); the default branch gives a foam-like η ≥ 0.1 from the body-roll mode
    (~5 rad/s) to the vertical mode (~178 rad/s), where the damper alone gives 0.006
    at 5 rad/s."""
    from sole_fem.calibration import loss_factor

    g = calibrate_grid(sole)
    np.testing.assert_allclose(g.k_m, 0.5 * g.k_n)
    assert g.tau_m == 0.1
    w = np.array([1.0, 5.0, 10.0, 20.0, 50.0, 178.0])
    kc = 1 + 1j * w * g.tau + 0.5 * 1j * w * g.tau_m / (1 + 1j * w * g.tau_m)
    np.testing.assert_allclose(g.loss_factor(w), kc.imag / kc.real, rtol=1e-12)
    assert np.all(g.loss_factor(w[1:]) >= 0.1)
    assert np.all(g.loss_factor(w[1:]) <= 0.3)
    bare = calibrate_grid(sole, maxwell_ratio=0.0)
    np.testing.assert_array_equal(bare.k_m, 0.0)
    np.testing.assert_allclose(bare.loss_factor(w), bare.tau * w, rtol=1e-12)
    assert bare.loss_factor(5.0) < 0.01
    assert loss_factor(5.0, g.tau, 0.5, 0.1) == pytest.approx(float(g.loss_factor(5.0)))


def test_maxwell_parameters_are_checked(sole):
    with pytest.raises(ValueError, match="maxwell_ratio"):
        calibrate_grid(sole, maxwell_ratio=-0.1)
    with pytest.raises(ValueError, match="maxwell_time"):
        calibrate_grid(sole, maxwell_time=0.0)


def test_patch_moments_are_counted(sole):
    """Each point's contact integrated over its patch (4 × 4 sub-points per cell):
    the patches' own second moments add to roll and pitch; counted in the moment
    equations, the bed of sub-points (each k_n / 16) matches K6's z, roll, pitch and
    yaw exactly again, where the point calibration would be ~1-2 % too stiff."""
    n = 4
    g0 = calibrate_grid(sole)
    dx, dy = g0.pitch
    ox = (np.arange(n) + 0.5) / n * dx - dx / 2
    oy = (np.arange(n) + 0.5) / n * dy - dy / 2
    O = np.array([(a, b) for b in oy for a in ox])
    moments = (float(np.mean(O[:, 0] ** 2)), float(np.mean(O[:, 1] ** 2)))
    assert moments[0] == pytest.approx(dx**2 * (1 - 1 / n**2) / 12)
    g = calibrate_grid(sole, patch_moments=moments)
    zt = -sole.thickness  # tangential springs at the points, normal springs at the sub-points

    def expanded(grid):
        sub = (grid.points[:, None, :2] + O[None]).reshape(-1, 2)
        pn = np.column_stack([sub, np.full(len(sub), zt)])
        Kn = grid_stiffness6(pn, np.repeat(grid.k_n, n * n) / n**2, 0.0)
        return Kn + grid_stiffness6(grid.points, 0.0, grid.k_t)

    K = expanded(g)
    np.testing.assert_allclose(np.diag(K)[2:], np.diag(sole.K6)[2:], rtol=1e-9)
    np.testing.assert_allclose(g.stiffness6(), K, rtol=1e-9, atol=1e-9 * np.abs(K).max())
    stiff = np.diag(expanded(g0))[3:5] / np.diag(sole.K6)[3:5] - 1
    assert np.all(stiff > 0.005), stiff
    with pytest.raises(ValueError, match="patch_moments"):
        calibrate_grid(sole, patch_moments=(-1.0, 0.0))
