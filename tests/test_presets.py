import numpy as np

from sole_fem.linear import plate_stiffness
from sole_fem.material import Material
from sole_fem.mesh import box_mesh
from sole_fem.model import SoleModel
from sole_fem.presets import build_default_sole_model
from sole_fem.stiffness import DEFAULT_MESH, DEFAULT_SIZE


def test_stored_default_is_not_stale():
    """data/soles/default.json must hold the K6 the current code computes for the
    default sole, material and mesh."""
    s = SoleModel.default()
    assert s.meta["mesh"]["divisions"] == list(DEFAULT_MESH)
    assert (s.length, s.width, s.thickness) == DEFAULT_SIZE
    mat = Material.from_dict(s.meta["material"])
    assert mat == Material()
    K6 = plate_stiffness(mat, box_mesh(*DEFAULT_SIZE, *DEFAULT_MESH))
    np.testing.assert_allclose(s.K6, K6, rtol=1e-9, atol=1e-9 * np.abs(K6).max())


def test_stored_controller_numbers_are_not_stale():
    """What the controller uses from data/soles/default.json — J(μ0), δ0 and the
    fitted F_z law — equal what the current code computes (rebuild:
    python -m sole_fem.presets)."""
    s = SoleModel.default()
    fresh = build_default_sole_model()
    np.testing.assert_allclose(s.J, fresh.J, rtol=1e-9, atol=1e-9 * np.abs(fresh.J).max())
    np.testing.assert_allclose(s.delta0, fresh.delta0, rtol=1e-9, atol=1e-9 * np.abs(fresh.delta0).max())
    assert s.fz0 == fresh.fz0
    a, b = s.fz_law["fitted"], fresh.fz_law["fitted"]
    assert a["kind"] == b["kind"] and a["fz_over_fz0"] == b["fz_over_fz0"]
    np.testing.assert_allclose(a["kf"], b["kf"], rtol=1e-9)
    assert s.fz_law["paper"] == fresh.fz_law["paper"]


def test_build_with_the_linear_method_gives_the_chain_rule_model():
    s = build_default_sole_model(mesh=(8, 5, 2), jacobian_method="linear_chain_rule")
    ref = SoleModel.from_K6(s.K6, s.fz0, s.length, s.width, s.thickness)
    np.testing.assert_allclose(s.J, ref.J)
    assert not s.has_fitted_law
