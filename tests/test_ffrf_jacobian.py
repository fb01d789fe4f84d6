"""cosim.ffrf_sole.jacobian: the Newton matrix built from Exudyn's pieces is Exudyn's,
and swapping the contact's share gives the matrix a full computation would."""

import numpy as np
import pytest

from cosim.ffrf_sole import FFRFSoleConfig, SoleRig, build_modes
from cosim.ffrf_sole.jacobian import ContactSwapJacobian

FZ = 39.0 * 9.81 / 2


@pytest.fixture(scope="module")
def coarse():
    cfg = FFRFSoleConfig(patches=(6, 4), max_pitch=0.04)
    return cfg, build_modes(cfg)


def _solver_at_end(rig, solver_type):
    """A fresh solver whose initial state is the rig's state at the end of its run
    (tilted, compressed, moving), with a 1 ms step."""
    import exudyn as exu

    mbs = rig.mbs
    sd = mbs.systemData
    cur, ini = exu.ConfigurationType.Current, exu.ConfigurationType.Initial
    sd.SetODE2Coordinates(sd.GetODE2Coordinates(configuration=cur), configuration=ini)
    sd.SetODE2Coordinates_t(sd.GetODE2Coordinates_t(configuration=cur), configuration=ini)
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.timeIntegration.numberOfSteps = 1
    ss.timeIntegration.endTime = 1e-3
    ss.timeIntegration.generalizedAlpha.spectralRadius = 0.8
    ss.linearSolver.solverType = getattr(exu.LinearSolverType, solver_type)
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, ss)
    it = solver.it
    it.currentStepSize = 1e-3
    solver.it = it
    return mbs, ss, solver


@pytest.mark.parametrize("kind", ["ffrf", "modal"])
@pytest.mark.parametrize("solver_type", ["EXUdense", "EigenSparse"])
def test_full_matrix_is_exudyns(coarse, kind, solver_type):
    cfg, modes = coarse
    rig = SoleRig(cfg, modes=modes, kind=kind, jacobian="exudyn", load=[0, 0, 0, 0.01 * FZ, 0.02 * FZ, 0], ramp=0.05)
    rig.run(t_end=0.08)
    mbs, ss, solver = _solver_at_end(rig, solver_type)
    q, _ = rig.sole.coordinates(mbs)
    assert np.linalg.norm(q[7:]) > 0 and abs(q[4]) + abs(q[5]) > 1e-5  # deformed and tilted
    rig.sole.pre_step(mbs, 1e-3)
    solver.ComputeNewtonJacobian(mbs, ss)
    J0 = np.array(solver.GetSystemJacobian())
    swap = ContactSwapJacobian(mbs, [rig.sole], cfg.contact_damping)
    J1 = swap.full(solver, mbs, ss)
    assert np.abs(J1 - J0).max() < 1e-12 * np.abs(J0).max()
    np.testing.assert_array_equal(np.array(solver.GetSystemJacobian()), J1)  # left in the solver


def test_swapping_the_contact_share_is_the_full_matrix(coarse):
    """A new contact K at the same state: the swapped matrix equals the recomputed one
    (the contact share is the only part that changed), and is what the solver holds."""
    cfg, modes = coarse
    rig = SoleRig(cfg, modes=modes, kind="ffrf", jacobian="exudyn", load=[0, 0, 0, 0, 0.02 * FZ, 0], ramp=0.05)
    rig.run(t_end=0.08)
    mbs, ss, solver = _solver_at_end(rig, "EigenSparse")
    sole = rig.sole
    sole.pre_step(mbs, 1e-3)
    swap = ContactSwapJacobian(mbs, [sole], cfg.contact_damping)
    swap(solver, mbs, ss)  # first request: full
    assert (swap.n_full, swap.n_swap) == (1, 0)
    # a different active set at the same Exudyn state
    K_before = sole.contact_stiffness.copy()
    q, q_t = sole.coordinates(mbs)
    sole.contact.anchor[:12, 0] -= 1e-3  # half the patches dragged beyond the cone: they slide
    Q0, K, D = sole.contact.linearize(q, q_t, 1e-3)
    assert sole.contact.frozen["slipping"].sum() == 12
    sole.contact_stiffness = K
    mbs.SetObjectParameter(sole.contact_object, "stiffnessMatrix", K)
    mbs.SetObjectParameter(sole.contact_object, "dampingMatrix", D)
    assert np.abs(K - K_before).max() > 1e-3 * np.abs(K_before).max()
    swap.contact_changed = True
    it = solver.it
    it.currentStepIndex += 1
    solver.it = it
    swap(solver, mbs, ss)
    assert (swap.n_full, swap.n_swap) == (1, 1)
    J_swap = np.array(solver.GetSystemJacobian())
    J_full = ContactSwapJacobian(mbs, [sole], cfg.contact_damping).full(solver, mbs, ss)
    assert np.abs(J_swap - J_full).max() < 1e-11 * np.abs(J_full).max()
    # a second request in the same step is a full computation
    swap.contact_changed = True
    swap(solver, mbs, ss)
    assert (swap.n_full, swap.n_swap) == (2, 1)


def test_rig_with_the_swap_matches_exudyns_jacobian(coarse):
    cfg, modes = coarse
    out = {}
    for jac in ("exudyn", "swap"):
        rig = SoleRig(cfg, modes=modes, kind="ffrf", jacobian=jac, load=[0, 0, 0, 0, 0.02 * FZ, 0], ramp=0.1)
        out[jac] = rig.run(t_end=0.25).final(0.05)
    for key in ("frame", "force"):
        np.testing.assert_allclose(
            out["swap"][key], out["exudyn"][key], rtol=1e-5, atol=1e-7 * np.abs(out["exudyn"][key]).max()
        )


def test_bad_jacobian_mode_is_refused(coarse):
    cfg, modes = coarse
    with pytest.raises(ValueError, match="jacobian 'numeric' is unknown; allowed: swap, exudyn"):
        SoleRig(cfg, modes=modes, jacobian="numeric")
