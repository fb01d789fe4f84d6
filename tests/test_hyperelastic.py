import numpy as np
import pytest
import skfem

from sole_fem.hyperelastic import HexFE, law_for, skfem_forms, solve_dirichlet
from sole_fem.linear import assemble
from sole_fem.material import Material
from sole_fem.mesh import bottom_nodes, box_mesh, top_nodes

MESH = box_mesh(0.224, 0.13, 0.02, 6, 4, 2)


def test_tangent_at_rest_equals_scikit_fem_linear_elasticity():
    fe = HexFE(MESH)
    mat = Material()
    _, K = fe.force_and_tangent(np.zeros(fe.ndof), law_for(mat, "neo_hookean"))
    K_lin = assemble(MESH, mat, with_mass=False).K
    assert abs(K - K_lin).max() <= 1e-12 * abs(K_lin).max()


def test_vectorised_assembly_equals_scikit_fem_forms_and_energy_derivatives():
    fe = HexFE(MESH)
    law = law_for(Material(), "neo_hookean")
    u = np.random.default_rng(0).normal(size=fe.ndof) * 3e-4
    f, K = fe.force_and_tangent(u, law)
    res, tan = skfem_forms(law.mu, law.lam)
    b = skfem.Basis(MESH, skfem.ElementVector(skfem.ElementHex1()), intorder=3)
    Ks = tan.assemble(b, u=b.interpolate(u))
    fs = res.assemble(b, u=b.interpolate(u))
    assert abs(Ks - K).max() <= 1e-10 * abs(K).max()
    assert np.abs(fs - f).max() <= 1e-10 * np.abs(f).max()
    du = np.random.default_rng(1).normal(size=fe.ndof) * 1e-7
    dE = fe.energy(u + du, law) - fe.energy(u - du, law)
    assert dE == pytest.approx(2 * f @ du, rel=1e-6)
    df = fe.internal_force(u + du, law) - fe.internal_force(u - du, law)
    assert np.linalg.norm(df - 2 * K @ du) <= 1e-6 * np.linalg.norm(df)


def _compress(model, strain):
    fe = HexFE(MESH)
    law = law_for(Material(), model)
    top, bot = top_nodes(MESH), bottom_nodes(MESH)
    H = 0.02
    fixed = np.concatenate([(3 * bot[:, None] + np.arange(3)).ravel(), (3 * top[:, None] + np.arange(3)).ravel()])
    vals = np.zeros(fixed.size)
    vals[len(bot) * 3 + 2 :: 3] = -strain * H
    r = solve_dirichlet(fe, law, fixed, vals, n_steps=2)
    f = fe.internal_force(r.u, law)
    return -f[3 * top + 2].sum(), r


def test_neo_hookean_agrees_with_linear_at_small_strain_and_stiffens_in_compression():
    f_lin, _ = _compress("linear", 1e-4)
    f_nh, r = _compress("neo_hookean", 1e-4)
    assert r.residual < 1e-10
    assert abs(f_nh / f_lin - 1) < 0.01
    # at 20 % compression the neo-Hookean block is clearly stiffer than linear
    f_lin20, _ = _compress("linear", 0.2)
    f_nh20, _ = _compress("neo_hookean", 0.2)
    assert f_nh20 / f_lin20 > 1.05


def test_bad_input():
    with pytest.raises(ValueError):
        law_for(Material(), "mooney")
    with pytest.raises(ValueError):
        HexFE("not a mesh")
    fe = HexFE(MESH)
    with pytest.raises(ValueError):
        solve_dirichlet(fe, law_for(Material(), "linear"), [0, 1], [0.0], n_steps=1)
