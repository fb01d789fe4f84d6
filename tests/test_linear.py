import numpy as np
import pytest
import scipy.sparse.linalg as spla
import skfem

from sole_fem.linear import (
    assemble,
    assemble_skfem,
    condense_plate,
    plate_stiffness,
    rigid_map,
)
from sole_fem.material import Material
from sole_fem.mesh import box_mesh, outline_mesh, rounded_rectangle

SOLE = (0.224, 0.13, 0.02)
DEFAULT_DIVS = (22, 13, 4)


def _distorted_box(seed=1):
    m = box_mesh(0.1, 0.06, 0.02, 5, 3, 3)
    rng = np.random.default_rng(seed)
    p = m.p.copy()
    inner = (
        (np.abs(np.abs(p[0]) - 0.05) > 1e-12)
        & (np.abs(np.abs(p[1]) - 0.03) > 1e-12)
        & (p[2] < -1e-12)
        & (p[2] > -0.02 + 1e-12)
    )
    h = np.array([0.02, 0.02, 0.0066])[:, None]
    p[:, inner] += 0.25 * h * rng.uniform(-1, 1, size=(3, inner.sum()))
    return skfem.MeshHex(p, m.t), inner


@pytest.mark.parametrize("kind", ["hex", "wedge"])
def test_patch_test_uniform_strain_is_reproduced_exactly(kind):
    if kind == "hex":
        mesh, inner = _distorted_box()
    else:
        mesh = outline_mesh(rounded_rectangle(0.1, 0.06, 0.015), 0.02, h=0.012, nz=3)
        inner = np.ones(mesh.p.shape[1], bool)
        inner[mesh.boundary_nodes()] = False
        assert inner.sum() > 10
    mats = assemble(mesh, Material(), with_mass=False)
    A = np.array([[1e-3, 2e-4, -3e-4], [5e-4, -2e-3, 1e-4], [-1e-4, 3e-4, 4e-3]])
    b = np.array([1e-5, -2e-5, 3e-5])
    u_exact = (A @ mesh.p + b[:, None]).T.ravel()
    dofs_in = (3 * np.flatnonzero(inner)[:, None] + np.arange(3)).ravel()
    dofs_bc = np.setdiff1d(np.arange(3 * mesh.p.shape[1]), dofs_in)
    K = mats.K
    rhs = -K[dofs_in][:, dofs_bc] @ u_exact[dofs_bc]
    u_in = spla.spsolve(K[dofs_in][:, dofs_in].tocsc(), rhs)
    assert np.max(np.abs(u_in - u_exact[dofs_in])) < 1e-10 * np.max(np.abs(u_exact))
    # the internal forces of a uniform strain are in equilibrium: K u has no interior load
    f = K @ u_exact
    assert np.max(np.abs(f[dofs_in])) < 1e-9 * np.max(np.abs(f))


def test_fast_assembly_equals_scikit_fem_forms():
    for mesh in (
        box_mesh(0.1, 0.05, 0.02, 4, 3, 2),
        outline_mesh(rounded_rectangle(0.1, 0.05, 0.01), 0.02, h=0.01, nz=2),
    ):
        mat = Material(E=0.5e6, nu=0.3, density=180.0)
        mats = assemble(mesh, mat)
        _, K2, M2 = assemble_skfem(mesh, mat)
        assert abs(mats.K - K2).max() < 1e-12 * abs(K2).max()
        assert abs(mats.M - M2).max() < 1e-12 * abs(M2).max()


def test_mass_matrix_total_mass_and_symmetry():
    mat = Material(density=200.0)
    mats = assemble(box_mesh(*SOLE, 6, 4, 2), mat)
    total = mat.density * np.prod(SOLE)
    ones_x = np.tile([1.0, 0.0, 0.0], mats.n_nodes)
    assert ones_x @ mats.M @ ones_x == pytest.approx(total, rel=1e-12)
    assert abs(mats.M - mats.M.T).max() < 1e-14 * abs(mats.M).max()
    assert abs(mats.K - mats.K.T).max() < 1e-9 * abs(mats.K).max()


def test_vertical_stiffness_with_zero_poisson_is_EA_over_H():
    mat = Material(nu=0.0)
    K6 = plate_stiffness(mat, box_mesh(*SOLE, *DEFAULT_DIVS))
    L, W, H = SOLE
    assert K6[2, 2] == pytest.approx(mat.E * L * W / H, rel=0.01)


def test_thin_pad_shear_and_torsion_match_thin_layer_values():
    """A thin bonded pad shears uniformly: k = G A / H, k_rz = G I_p / H with
    I_p = A (L² + W²) / 12. Free-edge effects are O(H / L): for H/L = 0.04 the error
    must stay below 1 %, and it must shrink when the pad is made thinner."""
    mat = Material()
    G = mat.shear_modulus
    L, W = 0.1, 0.08
    A, Ip = L * W, L * W * (L * L + W * W) / 12

    def errors(H, divs):
        K6 = plate_stiffness(mat, box_mesh(L, W, H, *divs))
        return np.array([K6[0, 0] / (G * A / H) - 1, K6[1, 1] / (G * A / H) - 1, K6[5, 5] / (G * Ip / H) - 1])

    e4 = errors(0.004, (25, 20, 2))
    assert np.all(np.abs(e4) < 0.01), e4
    e2 = errors(0.002, (50, 40, 2))
    assert np.all(np.abs(e2) < np.abs(e4)), (e2, e4)


def test_K6_symmetric_positive_definite_with_the_symmetries_of_the_box():
    K6 = plate_stiffness(Material(), box_mesh(*SOLE, *DEFAULT_DIVS))
    assert np.max(np.abs(K6 - K6.T)) < 1e-9 * np.max(np.abs(K6))
    assert np.all(np.linalg.eigvalsh(K6) > 0)
    scale = np.sqrt(np.outer(np.diag(K6), np.diag(K6)))
    # mirror symmetries x → -x, y → -y decouple everything except shear-x/pitch and shear-y/roll
    allowed = {(0, 4), (4, 0), (1, 3), (3, 1)}
    for i in range(6):
        for j in range(6):
            if i != j and (i, j) not in allowed:
                assert abs(K6[i, j]) < 1e-9 * scale[i, j], (i, j)
    # a shear of the top plate needs a moment at the top: K[0,4] = -K[0,0] H / 2 is the
    # pure-shear value (force F at the top of a layer in simple shear, moment about
    # the top centre of the bottom reaction); the FEM must be within 5 % of it
    assert K6[0, 4] == pytest.approx(-K6[0, 0] * SOLE[2] / 2, rel=0.05)
    assert K6[1, 3] == pytest.approx(K6[1, 1] * SOLE[2] / 2, rel=0.05)


def test_reference_point_change_is_a_congruence():
    mesh = box_mesh(*SOLE, 8, 5, 2)
    mats = assemble(mesh, Material(), with_mass=False)
    r1, r2 = np.zeros(3), np.array([0.05, -0.02, -0.01])
    K1 = condense_plate(mats, r1).K6
    K2 = condense_plate(mats, r2).K6
    d = r1 - r2
    P = np.eye(6)
    P[:3, 3:] = -np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
    np.testing.assert_allclose(K2, P.T @ K1 @ P, rtol=1e-9, atol=1e-9 * np.abs(K1).max())


def test_rigid_map_moves_points_rigidly():
    pts = np.array([[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]).T
    T = rigid_map(pts)
    q = np.array([1.0, 2.0, 3.0, 0.1, -0.2, 0.3])
    u = (T @ q).reshape(-1, 3)
    np.testing.assert_allclose(u, q[:3] + np.cross(q[3:], pts.T))


def test_wedge_outline_agrees_with_hex_box_for_a_rectangle():
    K_hex = plate_stiffness(Material(), box_mesh(*SOLE, *DEFAULT_DIVS))
    K_wedge = plate_stiffness(Material(), outline_mesh(rounded_rectangle(0.224, 0.13, 0.0), 0.02, h=0.01, nz=4))
    np.testing.assert_allclose(np.diag(K_wedge), np.diag(K_hex), rtol=0.02)


def test_bad_inputs():
    with pytest.raises(ValueError, match="Material"):
        assemble(box_mesh(*SOLE, 2, 2, 1), material="foam")
    with pytest.raises(ValueError, match="unsupported mesh"):
        assemble(skfem.MeshTri(), Material())
