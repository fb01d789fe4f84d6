"""Whole-body QP: reaches CoM and feet targets within joint limits; scene invariance."""

import numpy as np
import pinocchio as pin
import pytest

from sole_fem.geometry import rot_z
from walking_control.robot_model import build_pinocchio_model, half_sitting_q
from walking_control.wbc import WbcConfig, WholeBodyQP


@pytest.fixture(scope="module")
def model():
    return build_pinocchio_model()


def _targets(qp):
    k = qp.kinematics()
    com = k["com"] + np.array([0.02, -0.03, -0.015])
    XR = k["right"].copy()
    XL = k["left"].copy()
    XL[:3, 3] += [0.05, 0.01, 0.02]
    XL[:3, :3] = rot_z(0.1) @ XL[:3, :3]
    return com, XR, XL


def _rot_err(Ra, Rb):
    return float(np.linalg.norm(pin.log3(Ra.T @ Rb)))


@pytest.mark.parametrize("held", [None, ()], ids=["arms_held", "all_joints"])
def test_reaches_com_and_feet_targets_within_limits(model, held):
    q0 = half_sitting_q(model)
    cfg = WbcConfig() if held is None else WbcConfig(held_joint_prefixes=held)
    qp = WholeBodyQP(model, q0, cfg)
    com, XR, XL = _targets(qp)
    q_prev = qp.q.copy()
    vmax = model.velocityLimit[6:] * qp.config.dt
    for _ in range(40):
        qp.step(com, XR, XL)
        dqj = qp.q[7:] - q_prev[7:]
        assert np.all(np.abs(dqj) <= vmax * (1 + 1e-6) + 1e-9)
        q_prev = qp.q.copy()
    k = qp.kinematics()
    assert np.linalg.norm(k["com"] - com) < 1e-3
    for key, X in (("right", XR), ("left", XL)):
        assert np.linalg.norm(k[key][:3, 3] - X[:3, 3]) < 1e-3
        assert _rot_err(k[key][:3, :3], X[:3, :3]) < 1e-3
    # pelvis upright (roll/pitch), yaw halfway between the feet
    Rp = k["pelvis"][:3, :3]
    assert abs(Rp[2, 0]) < 2e-3 and abs(Rp[2, 1]) < 2e-3
    assert abs(np.arctan2(Rp[1, 0], Rp[0, 0]) - 0.05) < 5e-3
    qj = qp.q[7:]
    assert np.all(qj >= model.lowerPositionLimit[7:] - 1e-9)
    assert np.all(qj <= model.upperPositionLimit[7:] + 1e-9)
    assert qp.residuals["com_err"] < 1e-3
    # held joints (arms, hands, neck by default) keep their angles exactly
    moved = np.abs(qp.q[7:] - q0[7:]) > 1e-9
    names = [model.names[j] for j in range(2, model.njoints)]
    arms = np.array([n.startswith(("R_SHOULDER", "L_ELBOW", "NECK", "R_HAND")) for n in names])
    if held is None:
        assert not moved[arms].any() and qp.n_var == 6 + 14
    else:
        assert moved[arms].any() and qp.n_var == model.nv


def test_position_limits_hold_when_the_target_needs_more():
    model = build_pinocchio_model()
    q0 = half_sitting_q(model)
    knees = [3, 9]  # R_KNEE_P, L_KNEE_P in q[7:]
    for j in knees:  # half-sitting knee is 0.72 rad: leave it 0.08 rad of travel
        model.upperPositionLimit[7 + j] = 0.80
    cfg = WbcConfig(position_margin=0.0)
    qp = WholeBodyQP(model, q0, cfg)
    k = qp.kinematics()
    com = k["com"] + np.array([0.0, 0.0, -0.10])  # a squat deeper than the knees allow
    for _ in range(60):
        qp.step(com, k["right"], k["left"])
    qj = qp.q[7:]
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    assert np.all(qj >= lo - 1e-7) and np.all(qj <= hi + 1e-7)
    np.testing.assert_allclose(qj[knees], 0.80, atol=1e-6)  # the bound is active
    assert qp.kinematics()["com"][2] > com[2] + 0.01  # so the CoM target is not reached
    assert np.all(np.isfinite(qp.q))


def _proxsuite_minimizer(qp):
    """The last tick's QP (H, g, box as assembled) solved by ProxSuite alone, tightly."""
    from proxsuite import proxqp

    n = qp.n_var
    ref = proxqp.dense.QP(n, 0, 0, True)
    ref.settings.eps_abs, ref.settings.eps_rel, ref.settings.max_iter = 1e-13, 0.0, 10000
    ref.init(qp._H, qp._g, None, None, None, None, None, qp._lb, qp._ub)
    ref.solve()
    assert ref.results.info.status == proxqp.PROXQP_SOLVED
    return ref.results.x.copy()


@pytest.mark.parametrize("squat, box_active", [(0.0005, False), (0.10, True)])
def test_cholesky_step_is_the_box_qp_minimizer(model, squat, box_active):
    """Inside the box the Cholesky minimizer is taken, outside ProxSuite solves the box QP;
    either way the step is the box-constrained minimizer (here with eps_abs = 1e-12;
    at the default 1e-9 the box case differs by ProxSuite's tolerance, 8e-10 measured)."""
    q0 = half_sitting_q(model)
    qp = WholeBodyQP(model, q0, WbcConfig(eps_abs=1e-12, max_iter=1000))
    k = qp.kinematics()
    com = k["com"] + np.array([0.0, 0.0, -squat])
    for tick in range(3):
        q_before = qp.q.copy()
        qp.step(com, k["right"], k["left"])
        if tick == 0:
            assert qp.box_active is box_active
        x = _proxsuite_minimizer(qp)
        dq = pin.difference(model, q_before, qp.q)
        np.testing.assert_allclose(dq[qp._act], x, rtol=0, atol=1e-10)
        if qp.box_active:  # some joint is at its velocity bound
            assert np.any(np.isclose(np.abs(x[6:]), qp._vdt, rtol=0, atol=1e-10))
            assert qp.qp_iterations > 0
        else:
            assert qp.qp_iterations == 0


def _move_scene(q, X_new_old):
    """Apply a rigid world transform to the floating base of q."""
    M = pin.XYZQUATToSE3(q[:7])
    out = q.copy()
    out[:7] = pin.SE3ToXYZQUAT(X_new_old * M)
    return out


@pytest.mark.parametrize("yaw, shift", [(0.7, (1.3, -0.4, 0.05)), (-2.5, (-3.0, 2.0, 0.0))])
def test_translating_and_yawing_the_scene_leaves_joint_commands_unchanged(model, yaw, shift):
    q0 = half_sitting_q(model)
    a = WholeBodyQP(model, q0)
    com, XR, XL = _targets(a)
    T = pin.SE3(rot_z(yaw), np.array(shift))
    b = WholeBodyQP(model, _move_scene(q0, T))
    Th = T.homogeneous
    for _ in range(15):
        ja = a.step(com, XR, XL)
        jb = b.step(Th[:3, :3] @ com + Th[:3, 3], Th @ XR, Th @ XL)
        np.testing.assert_allclose(jb, ja, atol=1e-7)
    # and the floating bases are related by the same transform
    Ma = pin.XYZQUATToSE3(a.q[:7])
    Mb = pin.XYZQUATToSE3(b.q[:7])
    np.testing.assert_allclose((T * Ma).homogeneous, Mb.homogeneous, atol=1e-7)


def test_non_finite_target_is_a_clear_error_and_keeps_the_command(model):
    q0 = half_sitting_q(model)
    qp = WholeBodyQP(model, q0)
    k = qp.kinematics()
    with pytest.raises(ValueError, match="non-finite"):
        qp.step(np.array([np.nan, 0.0, 0.7]), k["right"], k["left"])
    np.testing.assert_array_equal(qp.q, q0)


def test_bad_configuration_is_rejected(model):
    with pytest.raises(ValueError, match="frame 'nope'"):
        WholeBodyQP(model, half_sitting_q(model), WbcConfig(torso_frame="nope"))
    with pytest.raises(ValueError, match="configuration"):
        WholeBodyQP(model, np.zeros(3))


def test_reduced_model_follows_a_reset_of_the_held_joints(model):
    """The QP's kinematics lock the held joints (arms) at their commanded angles: after a
    reset that moves an arm, its COM is the full model's at the new configuration."""
    q0 = half_sitting_q(model)
    qp = WholeBodyQP(model, q0)
    q1 = q0.copy()
    jid = model.getJointId("R_SHOULDER_P")
    q1[model.joints[jid].idx_q] += 0.8
    qp.reset(q1)
    k = qp.kinematics()  # full model at q1
    qp.step(k["com"], k["right"], k["left"])
    np.testing.assert_allclose(qp._com_before, k["com"], atol=1e-12)
    assert abs(qp.q[model.joints[jid].idx_q] - q1[model.joints[jid].idx_q]) == 0.0  # held
    # and the arm's mass really moved the COM (the test could fail)
    assert np.linalg.norm(k["com"] - WholeBodyQP(model, q0).kinematics()["com"]) > 1e-3


def test_task_summary_and_step_are_the_last_ticks(model):
    """task_summary: zeros / NaN before a step; then the residual dict's norms, the
    predicted CoM c + J_c Δq (near the new CoM), and dq the integrated step."""
    q0 = half_sitting_q(model)
    qp = WholeBodyQP(model, q0)
    e, r, c = qp.task_summary()
    assert not e.any() and not r.any() and np.isnan(c).all()
    assert not qp.dq.any()
    com, XR, XL = _targets(qp)
    com_before = qp.kinematics()["com"]
    qp.step(com, XR, XL)
    e, r, c = qp.task_summary()
    res = qp.residuals
    np.testing.assert_array_equal(e, [res["com_err"], res["right_err"], res["left_err"], res["upright_err"]])
    np.testing.assert_array_equal(r, [res["com"], res["right"], res["left"], res["upright"]])
    assert abs(e[0] - np.linalg.norm(com - com_before)) < 1e-12
    moved = np.linalg.norm(c - com_before)  # first order: a small part of the move is left
    assert moved > 1e-3 and np.linalg.norm(c - qp.kinematics()["com"]) < 0.05 * moved
    np.testing.assert_allclose(pin.integrate(model, q0, qp.dq), qp.q, rtol=0.0, atol=1e-12)
    e[:] = 1.0  # copies: the next summary is unchanged
    assert qp.task_summary()[0][0] == res["com_err"]


def test_a_step_assembles_the_task_rows_pinocchio_gives_at_its_configuration(model):
    """The tick's one kinematics pass (the CoM Jacobian, which also fills the joint
    Jacobians and placements) gives the same task matrix as Pinocchio's CoM and LOCAL
    frame Jacobians computed on their own at the configuration the step started from."""
    qp = WholeBodyQP(model, half_sitting_q(model))
    com, XR, XL = _targets(qp)
    for _ in range(3):  # away from the start configuration
        qp.step(com, XR, XL)
    q_r = qp.q[qp._q_r_idx].copy()
    qp.step(com, XR, XL)
    rm = qp._rmodel
    rd = rm.createData()
    pin.computeJointJacobians(rm, rd, q_r)
    pin.updateFramePlacements(rm, rd)
    LOCAL = pin.ReferenceFrame.LOCAL
    J = {k: pin.getFrameJacobian(rm, rd, qp._rfid[k], LOCAL) for k in ("right", "left", "pelvis", "torso")}
    want = np.vstack([pin.jacobianCenterOfMass(rm, rd, q_r), J["right"], J["left"], J["pelvis"][3:], J["torso"][3:]])
    assert want.shape == qp._A.shape
    np.testing.assert_allclose(qp._A, want, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(qp._com_before, pin.centerOfMass(rm, rd, q_r), rtol=0.0, atol=1e-14)
