import numpy as np
import pytest

from sole_fem.contact import SoleContact
from sole_fem.ground import GravelGround
from sole_fem.linear import assemble, condense_plate
from sole_fem.material import Material
from sole_fem.mesh import box_mesh
from sole_fem.model import FZ0_DEFAULT

MESH = box_mesh(0.224, 0.13, 0.02, 10, 6, 2)


@pytest.fixture(scope="module", params=["linear", "neo_hookean"])
def sole(request):
    return SoleContact(MESH, Material(), model=request.param)


def _arms(res):
    """Moment point and contact points of the equilibrium statement: the current
    plate origin and current points (large deformation), or the rest origin and rest
    points (small-strain linear elasticity is only balanced in the reference state)."""
    if res.info["model"] == "linear":
        pts = res.contact_points.copy()
        pts[:, :2] = res.bottom_xy
        pts[:, 2] -= res.u[3 * res.bottom + 2]
        return np.zeros(3), pts
    return res.delta[:3], res.contact_points


def _check_equilibrium(res, tension_tol=0.0):
    R = res.reaction
    F_ground = R.sum(0)
    Fw = res.wrench_world[:3]
    assert np.linalg.norm(F_ground - Fw) <= 1e-8 * np.linalg.norm(Fw)
    # moment of the ground reactions about the plate origin = applied moment
    p, pts = _arms(res)
    M_ground = np.cross(pts - p, R).sum(0)
    assert np.linalg.norm(M_ground - res.wrench_world[3:]) <= 1e-8 * np.linalg.norm(Fw) * 0.224
    # no tensile contact force, nothing pulled off the ground
    assert np.all(R[res.active, 2] >= -tension_tol)
    assert res.info["max_tension_N"] <= tension_tol
    assert np.all(R[~res.active] == 0)


@pytest.mark.parametrize("cop", [(0.0, 0.0), (0.05, 0.0), (-0.03, 0.04), (0.08, -0.03)])
def test_wrench_driven_equilibrium_and_cop(sole, cop):
    mu = np.array([3.0, -2.0, FZ0_DEFAULT, cop[0], cop[1], 0.05])
    res = sole.solve(mu=mu)
    assert res.iterations < 20
    assert np.allclose(res.mu, mu, rtol=1e-9, atol=1e-9)
    # near a corner the active set can hang on one boundary node; the solver then
    # keeps it in contact and reports its (small) tension: bounded at 1e-3 F_z here
    _check_equilibrium(res, tension_tol=0.0 if abs(cop[0]) < 0.07 else 1e-3 * FZ0_DEFAULT)
    # on flat ground the CoP of the contact pressures is the applied moment/force ratio
    R = res.reaction
    p, x = _arms(res)
    zg = x[res.active, 2].mean()
    w = res.wrench_world
    tau_g = w[3:] + np.cross(p - np.array([0, 0, zg]), w[:3])
    cop_ground = np.array([-tau_g[1], tau_g[0]]) / w[2]
    cop_press = (x[:, :2] * R[:, 2:3]).sum(0) / R[:, 2].sum()
    assert np.allclose(cop_press, cop_ground, rtol=1e-8, atol=1e-8 * 0.224)


def test_lifted_region_grows_with_the_moment(sole):
    fractions = []
    for x in (0.0, 0.045, 0.065, 0.08, 0.095):
        res = sole.solve(mu=[0, 0, FZ0_DEFAULT, x, 0, 0])
        fractions.append(res.contact_fraction)
        # the lifted nodes are at the heel (behind the CoP) when the CoP moves forward
        if x > 0.03:
            lifted = ~res.active
            assert res.bottom_xy[lifted, 0].max() < x and res.bottom_xy[lifted, 0].min() == -0.112
    assert fractions[0] == 1.0
    assert all(b < a for a, b in zip(fractions, fractions[1:]))


def test_delta_driven_inverts_wrench_driven(sole):
    res = sole.solve(mu=[1.0, 2.0, 150.0, 0.04, -0.02, 0.0])
    back = sole.solve(delta=res.delta)
    assert np.allclose(back.wrench, res.wrench, rtol=1e-7, atol=1e-7 * 150)


def test_linear_full_contact_matches_bonded_K6():
    sc = SoleContact(MESH, Material(), model="linear")
    cond = condense_plate(assemble(MESH, Material(), with_mass=False))
    res = sc.solve(mu=[0, 0, FZ0_DEFAULT, 0, 0, 0])
    assert res.contact_fraction == 1.0
    q = cond.plate_motion([0, 0, -FZ0_DEFAULT, 0, 0, 0])
    assert np.allclose(res.delta, q, rtol=1e-9, atol=1e-12)


def test_gravel_contact_patch():
    g = GravelGround(seed=4, extent=(-0.15, 0.15, -0.1, 0.1))
    sc = SoleContact(MESH, Material(), model="neo_hookean", ground=g)
    res = sc.solve(mu=[0, 0, FZ0_DEFAULT, 0, 0, 0])
    _check_equilibrium(res)
    assert 0.02 < res.contact_fraction < 1.0
    # contact nodes sit on the ground below their rest x, y; free nodes are above it
    x = res.contact_points
    h = sc.ground_height(res.bottom_xy[:, 0], res.bottom_xy[:, 1])
    assert np.allclose(x[res.active], np.column_stack([res.bottom_xy, h])[res.active], atol=1e-12)
    assert np.all(x[~res.active, 2] >= h[~res.active] - 1e-10 - res.info["max_penetration_m"])
    assert res.info["max_penetration_m"] < 1e-6
    # softer than flat ground: more compression for the same force
    flat = SoleContact(MESH, Material(), model="neo_hookean").solve(mu=[0, 0, FZ0_DEFAULT, 0, 0, 0])
    assert res.delta[2] < flat.delta[2]
    assert np.isclose(res.pressure @ sc.area, FZ0_DEFAULT, rtol=1e-3)


def test_bad_input(sole):
    with pytest.raises(ValueError, match="exactly one"):
        sole.solve()
    with pytest.raises(ValueError, match="F_z"):
        sole.solve(mu=[0, 0, -10, 0, 0, 0])
    with pytest.raises(ValueError, match="outside the footprint"):
        sole.solve(mu=[0, 0, 100, 0.2, 0, 0])
    with pytest.raises(ValueError):
        sole.solve(delta=[0, 0, 1])
    with pytest.raises(ValueError):
        SoleContact(MESH, ground="flat")
