"""cosim.ffrf_sole.modes: the reduced basis of the sole and its mass properties."""

import math

import numpy as np
import pytest

from cosim.ffrf_sole import build_modes, reduced_plate_stiffness


@pytest.fixture(scope="module")
def cfg(ffrf_cfg):
    return ffrf_cfg


@pytest.fixture(scope="module")
def modes(ffrf_modes):
    return ffrf_modes


def test_mode_basis_is_ritz_orthogonal_and_clamped_at_the_top(modes):
    Phi = modes.Phi
    Mr = Phi.T @ (modes.M @ Phi)
    Kr = Phi.T @ (modes.K @ Phi)
    assert np.allclose(Mr, np.eye(modes.n_modes), atol=1e-8)
    assert np.allclose(Kr, np.diag(modes.omega2), atol=1e-6 * modes.omega2.max())
    top_dofs = (3 * modes.top[:, None] + np.arange(3)).ravel()
    assert np.abs(Phi[top_dofs]).max() == 0.0  # top bonded to the frame (the foot)
    assert modes.n_modes == 3 + 12 * 7 + 6
    assert np.all(modes.omega2 > 0)
    # patch areas tile the sole
    assert math.isclose(modes.patch_area.sum(), 0.224 * 0.13, rel_tol=1e-12)


def test_reduced_stiffness_matches_full_fem(modes, cfg):
    """Static compression / roll / pitch of the reduced sole (patches stuck by the
    penalty) within 4 % of the full linear FEM with a bonded bottom."""
    from sole_fem.linear import assemble, condense_plate

    K6 = condense_plate(assemble(modes.mesh, cfg.material, with_mass=False)).K6
    K6r = reduced_plate_stiffness(modes, cfg)
    ratio = np.diag(K6r) / np.diag(K6)
    assert np.all(ratio[[2, 3, 4]] < 1.0)  # penalty contact can only soften
    assert np.all(np.abs(ratio[[2, 3, 4]] - 1) < 0.04), ratio


def test_interface_modes_alone_are_far_too_stiff(cfg):
    """Why the bottom attachment modes are there: with the 12 HCB interface modes
    only (top clamped, bottom free), the standing sole is > 10× too stiff in
    compression and tilt (measured ~70×)."""
    from sole_fem.linear import assemble, condense_plate

    m = build_modes(cfg, n_eig=12, static_modes=False)
    K6 = condense_plate(assemble(m.mesh, cfg.material, with_mass=False)).K6
    ratio = np.diag(reduced_plate_stiffness(m, cfg)) / np.diag(K6)
    assert np.all(ratio[[2, 3, 4]] > 10.0), ratio


def test_rigid_mass_properties_are_the_box_and_exudyns(modes, cfg):
    """The foam's mass, centre of mass and inertia about the sole-frame origin from
    the consistent mass matrix: exactly the homogeneous box's (trilinear elements
    integrate x x exactly), and the numbers Exudyn's FFRF interface forms."""
    from exudyn.FEM import ObjectFFRFreducedOrderInterface

    from sole_fem.export import to_fem_interface

    L, W, H, rho = cfg.length, cfg.width, cfg.thickness, cfg.density
    mass, com, J = modes.rigid_mass_properties()
    m_box = rho * L * W * H
    assert math.isclose(mass, m_box, rel_tol=1e-12)
    np.testing.assert_allclose(com, [0.0, 0.0, -H / 2], atol=1e-15)
    # box about its top-face centre: J_xx = m (W² + H²)/12 + m (H/2)², ...
    Jb = np.diag(
        [
            m_box * (W * W + H * H) / 12 + m_box * H * H / 4,
            m_box * (L * L + H * H) / 12 + m_box * H * H / 4,
            m_box * (L * L + W * W) / 12,
        ]
    )
    np.testing.assert_allclose(J, Jb, rtol=1e-12, atol=1e-15)
    fem = to_fem_interface(modes.mats)
    fem.modeBasis = {"matrix": modes.Phi, "type": "HCBmodes"}
    cms = ObjectFFRFreducedOrderInterface(fem)
    assert math.isclose(cms.totalMass, mass, rel_tol=1e-12)
    np.testing.assert_allclose(cms.chiU, com, atol=1e-15)
    np.testing.assert_allclose(cms.inertiaLocal, J, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(
        modes.translation_participation(), cms.mPhitTPsi, rtol=1e-10, atol=1e-12 * np.abs(cms.mPhitTPsi).max()
    )
