"""cosim.ffrf_sole.modal: the modal sole (rigid body + linear modal coordinates)
against the exact FFRF body on the one-sole rig: same compression, tilt and forces."""

import numpy as np
import pytest

from cosim.ffrf_sole import ModalSole, SoleRig

FZ = 39.0 * 9.81 / 2


@pytest.fixture(scope="module")
def rigs(ffrf_cfg, ffrf_modes):
    """Standing, with a 2 cm forward CoP offset and a 2 cm sideways one, both kinds."""
    loads = {"standing": None, "pitch": [0, 0, 0, 0, 0.02 * FZ, 0], "roll": [0, 0, 0, -0.02 * FZ, 0, 0]}
    out = {}
    for name, load in loads.items():
        for kind in ("ffrf", "modal"):
            # 0.8 s: the block's ~10 Hz rocking on the sole, excited by the ramp, has
            # decayed below 0.1 % of the load by then
            r = SoleRig(ffrf_cfg, modes=ffrf_modes, kind=kind, load=load, ramp=0.1).run(t_end=0.8, sample_every=20)
            out[name, kind] = (r, r.final(0.05))
    return out


@pytest.mark.parametrize("case", ["standing", "pitch", "roll"])
def test_modal_matches_ffrf_on_the_rig(rigs, case):
    rf, f = rigs[case, "ffrf"]
    rm, m = rigs[case, "modal"]
    # compression and the tilt the load asks for, within 2 % of the FFRF body
    assert m["frame"][2] == pytest.approx(f["frame"][2], rel=0.02)
    axis = {"pitch": 4, "roll": 3}.get(case)
    if axis is not None:
        assert abs(f["frame"][axis]) > 1e-4
        assert m["frame"][axis] == pytest.approx(f["frame"][axis], rel=0.02)
    # the ground carries block + foam in both, and the forces agree to 2 % of the load
    for r, fin in ((rf, f), (rm, m)):
        assert fin["force"][2] == pytest.approx(r.expected_fz, rel=1e-3)
    assert np.all(np.abs(m["force"] - f["force"]) < 0.02 * rf.expected_fz)
    assert np.all(np.abs(m["cop"] - f["cop"]) < 2e-4)


def test_modal_converges_like_ffrf_on_the_rig(rigs):
    """Same steps and contact: the modal sole's Newton solve needs the FFRF body's
    number of iterations (within 2 %): the dropped terms do not change convergence."""
    rf, _ = rigs["standing", "ffrf"]
    rm, _ = rigs["standing", "modal"]
    assert rm.steps == rf.steps
    assert abs(rm.newton_iterations - rf.newton_iterations) <= 0.02 * rf.newton_iterations


def test_gravity_loads_the_modes(ffrf_cfg, ffrf_modes):
    """Ψᵀ Rᵀ g on the modes (Ψ = Nᵀ M Φ): the modal load of the foam's weight, by
    definition the work of the nodal weights M N g on the mode shapes."""
    import exudyn as exu

    from cosim.ffrf_sole import ep_rotation

    sole = ModalSole(ffrf_cfg, modes=ffrf_modes)
    mbs = exu.SystemContainer().AddSystem()
    e = np.array([0.98, 0.1, -0.15, 0.05]) / np.linalg.norm([0.98, 0.1, -0.15, 0.05])
    R = ep_rotation(e)
    sole.add_to(mbs, [0.0, 0.0, 0.1], rotation=R)
    q = np.r_[0.0, 0.0, 0.1, e, np.zeros(ffrf_modes.n_modes)]
    f = sole._extra_force(q)
    g_local = R.T @ np.array([0.0, 0.0, -9.81])
    nodal = np.tile(g_local, ffrf_modes.nodes.shape[0])
    np.testing.assert_allclose(
        f[7:], ffrf_modes.Phi.T @ (ffrf_modes.M @ nodal), rtol=1e-10, atol=1e-12 * np.abs(f).max()
    )
    assert np.all(f[:7] == 0.0)
