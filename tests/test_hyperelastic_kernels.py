"""The compiled element loops of the hyperelastic assembly against the numpy contraction."""

import numpy as np
import pytest

from sole_fem.hyperelastic import HexFE, law_for
from sole_fem.material import Material
from sole_fem.mesh import box_mesh

MESH = box_mesh(0.224, 0.13, 0.02, 6, 4, 2)


@pytest.mark.parametrize("model", ["neo_hookean", "linear"])
def test_compiled_assembly_equals_the_numpy_contraction(model):
    """The compiled element loop and the vectorised einsum contraction give the same
    forces and tangent (both laws), and the compiled det F check sees an inverted
    element."""
    fe = HexFE(MESH)
    law = law_for(Material(), model)
    u = np.random.default_rng(2).normal(size=fe.ndof) * 3e-4
    f, K = fe.force_and_tangent(u, law)
    fn, Kn = fe.force_and_tangent_numpy(u, law)
    assert abs(K - Kn).max() <= 1e-12 * abs(Kn).max()
    assert np.abs(f - fn).max() <= 1e-12 * np.abs(fn).max()
    assert np.abs(fe.internal_force(u, law) - fn).max() <= 1e-12 * np.abs(fn).max()
    assert fe.min_detF(u) == pytest.approx(np.linalg.det(fe.deformation_gradient(u)).min(), rel=1e-12)
    # squash one element flat beyond inversion
    bad = np.zeros(fe.ndof)
    bad[3 * fe.conn[0, :] + 2] = -np.where(MESH.p[2, fe.conn[0]] > MESH.p[2, fe.conn[0]].min(), 0.02, 0.0)
    assert fe.min_detF(bad) <= 0
    if model == "neo_hookean":
        with pytest.raises(FloatingPointError):
            fe.force_and_tangent(bad, law)
