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
    r = compute_stiffness(material=mat, size=(0.2, 0.1, 0.02), mass=40.0, mesh=COARSE,
                          jacobian_method="linear_chain_rule")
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
