import numpy as np
import pytest

from sole_fem.estimator import DEFAULT_SURROGATE, LinearEstimator, SurrogateEstimator, build_table, sample_envelope
from sole_fem.model import SoleModel


@pytest.fixture(scope="module")
def sole():
    return SoleModel.default()


def test_linear_estimator_round_trip(sole):
    est = LinearEstimator(sole)
    rng = np.random.default_rng(0)
    for _ in range(5):
        delta = sole.delta0 + rng.normal(size=6) * np.array([1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3])
        mu = est.mu_of_delta(delta)
        assert np.allclose(est(mu), delta, rtol=1e-9, atol=1e-13)
    assert np.allclose(est(sole.mu0), sole.delta0)
    # the paper's F_z scaling: at 1.5 F_z0 the tilt per CoP offset is 1/1.5 of J(μ0)'s
    mu = sole.mu0 + np.array([0, 0, 0.5 * sole.fz0, 0.01, 0, 0])
    d_const = LinearEstimator(sole)(mu)
    d_paper = LinearEstimator(sole, "dsp")(mu)
    assert d_paper[4] == pytest.approx(d_const[4] / 1.5, rel=1e-9)
    with pytest.raises(ValueError):
        LinearEstimator(sole, "walk")
    with pytest.raises(ValueError):
        est([1, 2, 3])


def test_table_is_exact_at_its_nodes_mirrored_and_first_order_in_shear():
    from sole_fem.contact import SoleContact
    from sole_fem.material import Material
    from sole_fem.mesh import box_mesh

    sc = SoleContact(box_mesh(0.224, 0.13, 0.02, 6, 4, 2), Material(), model="neo_hookean")
    est = build_table(sc, 0.224, 0.13, 0.02, 191.3, grid=((0, 0.3, 0.6), (0, 0.4), (0.5, 1.0)), progress=False)
    for sx, sy, f in ((1, 1, 1.0), (-1, 1, 0.5), (-1, -1, 1.0)):
        mu = [0, 0, 191.3 * f, sx * 0.6 * 0.112, sy * 0.4 * 0.065, 0]
        d = sc.solve(mu=mu).delta
        assert np.abs(est(mu) - d).max() <= 1e-12 * np.abs(d).max()
    # shear and yaw at a node (same ground CoP): taken to first order, so the error is
    # a small fraction of the change they cause
    H = 0.02
    mu = np.array([4.0, -3.0, 191.3, 0.3 * 0.112 + H * 4.0 / 191.3, 0.4 * 0.065 - H * 3.0 / 191.3, 0.1])
    d = sc.solve(mu=mu).delta
    d0 = sc.solve(mu=[0, 0, 191.3, 0.3 * 0.112, 0.4 * 0.065, 0]).delta
    assert np.all(np.abs(est(mu) - d) <= 0.05 * np.abs(d - d0) + 1e-3 * np.abs(d))
    assert np.allclose(est(np.array([0.0, 0, 0, 0, 0, 0])), 0)
    with pytest.raises(ValueError):
        SurrogateEstimator(np.zeros((2, 2, 2, 24)), 0.224, 0.13, 0.02, 191.3)


def test_stored_surrogate_against_fresh_fem_solves(sole):
    """The stored surrogate against fresh nonlinear FEM solves at 8 random loads and
    CoPs over its envelope that it was neither built on (grid nodes) nor measured on
    (seed 12345, not its held-out seed): within twice its recorded held-out error, and
    better than every linear model (J(μ0), the paper's law, the fitted law) in every
    component of δ on the same solves."""
    from sole_fem.contact import SoleContact
    from sole_fem.material import Material
    from sole_fem.mesh import box_mesh

    est = SurrogateEstimator.load(DEFAULT_SURROGATE)
    meta = est.meta
    assert meta["seed"] != 12345
    sc = SoleContact(box_mesh(sole.length, sole.width, sole.thickness, *meta["mesh"]), Material(), model="neo_hookean")
    mus = sample_envelope(8, 12345, sole.length, sole.width, 2 * sole.fz0)
    d_fem = np.array([sc.solve(mu=mu).delta for mu in mus])
    err = np.abs(np.array([est(mu) for mu in mus]) - d_fem).max(axis=0)
    assert np.all(err <= 2 * np.array(meta["held_out"]["max_abs"]) + 1e-9), err
    for phase in ("const", "dsp", "fitted"):
        lin = LinearEstimator(sole, phase)
        lin_err = np.abs(np.array([lin(mu) for mu in mus]) - d_fem).max(axis=0)
        assert np.all(err < lin_err), (phase, err, lin_err)
