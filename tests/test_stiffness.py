import numpy as np
import pytest

from sole_fem.linear import plate_stiffness
from sole_fem.material import Material
from sole_fem.mesh import box_mesh
from sole_fem.model import SoleModel
from sole_fem.stiffness import JACOBIAN_METHODS, compute_stiffness

COARSE = (8, 5, 2)


def test_linear_chain_rule_result_is_consistent():
    mat = Material(E=0.4e6, nu=0.3)
    r = compute_stiffness(
        material=mat, size=(0.2, 0.1, 0.02), mass=40.0, mesh=COARSE, jacobian_method="linear_chain_rule"
    )
    # K6 from the rest tangent of the contact solver = the linear FEM's, to round-off
    # (entries that are zero by symmetry compared at the matrix's scale)
    K_lin = plate_stiffness(mat, box_mesh(0.2, 0.1, 0.02, *COARSE))
    np.testing.assert_allclose(r.K6, K_lin, rtol=1e-9, atol=1e-12 * np.abs(K_lin).max())
    ref = SoleModel.from_K6(r.K6, 40.0 * 9.81 / 2, 0.2, 0.1, 0.02)
    np.testing.assert_allclose(r.J, ref.J)
    np.testing.assert_allclose(r.delta0, ref.delta0)
    assert r.fz0 == pytest.approx(196.2)
    assert (r.n_nodes, r.n_elements) == (9 * 6 * 3, 80)
    assert r.sole_model.meta["material"] == mat.to_dict()
    assert r.sole_model.meta["mesh"]["divisions"] == list(COARSE)
    d = r.to_json_dict()
    assert set(d) >= {"K6", "J", "delta0", "mesh", "wall_time_s"}


def test_methods_agree_on_the_vertical_stiffness_at_small_load():
    """The contact method linearizes a nonlinear sole at F_z0; at a tiny robot mass its
    vertical tangent must approach the linear bonded value (contact fully closed)."""
    assert "contact_neo_hookean" in JACOBIAN_METHODS
    lin = compute_stiffness(mass=0.5, mesh=COARSE, jacobian_method="linear_chain_rule")
    nl = compute_stiffness(mass=0.5, mesh=COARSE, jacobian_method="contact_neo_hookean")
    assert nl.J[2, 2] == pytest.approx(lin.J[2, 2], rel=0.02)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"size": (0.2, 0.1)}, "three lengths"),
        ({"size": (0.2, 0.1, 0.2)}, "thickness"),
        ({"mass": -1.0}, "mass"),
        ({"mesh": (2, 2)}, "NX NY NZ"),
        ({"mesh": (2, 2, 0)}, "≥ 1"),
        ({"mesh": (1000, 1000, 10)}, "at most"),
        ({"jacobian_method": "magic"}, "unknown jacobian method"),
    ],
)
def test_bad_inputs(kwargs, word):
    with pytest.raises(ValueError) as exc:
        compute_stiffness(**kwargs)
    assert word in str(exc.value)


def test_nonlinear_solves_converge_or_fail_clearly_across_the_parameter_range():
    """softsole stiffness's contact solve over E = 1e4 … 1e9 Pa, ν = 0 … 0.499, soles
    of 5 cm … 1 m and loads of 1e-3 … 1e2 × the nominal (coarse mesh): every case
    whose mean contact pressure stays below E converges — at strains ~1e-4 and below
    (down to 1e-11 at E = 1e9, 1e-3 × the load) to the linear K6's compression within
    0.1 %: the tolerances are relative to the problem's forces — and a case that does not converge (the foam asked to carry far
    more than its modulus) raises ContactSolveError naming the load and material and
    what to try."""
    from sole_fem.contact import ContactSolveError

    n_ok = n_lin = 0
    for E in (1e4, 1e6, 1e9):
        for nu in (0.0, 0.31, 0.499):
            for size in ((0.05, 0.03, 0.005), (0.224, 0.13, 0.02), (1.0, 0.6, 0.1)):
                for load in (1e-3, 1.0, 100.0):
                    mass = 39.0 * load
                    pressure = mass * 9.81 / 2 / (size[0] * size[1])
                    try:
                        r = compute_stiffness(material=Material(E=E, nu=nu), size=size, mass=mass, mesh=(4, 3, 2))
                    except ContactSolveError as exc:
                        msg = str(exc)
                        assert pressure > E, f"E={E} nu={nu} size={size} load={load}: {msg}"
                        assert f"E = {E:.4g} Pa" in msg and "N" in msg
                        assert "use a smaller load" in msg or "try" in msg
                        continue
                    n_ok += 1
                    assert np.all(np.isfinite(r.J)) and np.all(np.isfinite(r.delta0))
                    assert r.delta0[2] < 0
                    if pressure < 1e-4 * E:  # strain ~1e-4: the linear regime
                        lin = -np.linalg.solve(r.K6, [0, 0, r.fz0, 0, 0, 0])[2]
                        assert r.delta0[2] == pytest.approx(lin, rel=1e-3), (E, nu, size, load)
                        n_lin += 1
    assert n_ok >= 70 and n_lin >= 15  # of 81


@pytest.mark.parametrize("mesh", [(1, 1, 1), (2, 1, 1), (1, 1, 3)])
def test_coarsest_meshes_solve(mesh):
    """One element across (every node on the top or the bottom face): the contact
    solve still runs, and compresses the sole within 10 % of the default mesh's."""
    r = compute_stiffness(mesh=mesh)
    ref = SoleModel.default()
    assert r.delta0[2] == pytest.approx(ref.delta0[2], rel=0.1)
