"""walking_control.wbc_kernels: the task errors equal Pinocchio's logarithms (and
rotations beyond a quarter turn are flagged); the box-free minimizer solves H x = −g
and refuses non-finite errors."""

import numpy as np
import pinocchio as pin
import pytest

from walking_control.wbc_kernels import assemble_and_solve, task_errors


def test_task_errors_equal_pinocchio():
    rng = np.random.default_rng(5)
    X = [pin.SE3(pin.exp3(rng.normal(size=3) * 0.2), rng.normal(size=3)) for _ in range(6)]
    R_up = pin.exp3(np.array([0.0, 0.0, 0.4]))
    e = np.empty(21)
    com_ref, com = np.array([0.1, 0.0, 0.8]), np.array([0.0, 0.02, 0.79])
    assert task_errors(e, com_ref, com, *(x.homogeneous for x in X), R_up) == 0
    np.testing.assert_allclose(e[0:3], com_ref - com, rtol=0.0, atol=1e-16)
    np.testing.assert_allclose(e[3:9], pin.log6(X[0].actInv(X[1])).vector, rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(e[9:15], pin.log6(X[2].actInv(X[3])).vector, rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(e[15:18], pin.log3(X[4].rotation.T @ R_up), rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(e[18:21], pin.log3(X[5].rotation.T @ R_up), rtol=0.0, atol=1e-15)
    upside_down = pin.SE3(pin.exp3(np.array([3.0, 0.0, 0.0])), np.zeros(3))
    hs = [x.homogeneous for x in X]
    hs[5] = upside_down.homogeneous
    assert task_errors(e, com_ref, com, *hs, R_up) == 8  # the torso: bit 3


def test_minimizer_solves_the_normal_equations_and_refuses_nan():
    rng = np.random.default_rng(2)
    m, n = 21, 8
    A, sw, e = rng.normal(size=(m, n)), np.full(m, 2.0), rng.normal(size=m) * 1e-3
    diag = np.full(n, 1e-3)
    q = np.zeros(7 + n - 6)
    qj_idx = np.arange(7, 7 + n - 6)
    lim = np.ones(n - 6)
    lb, ub = np.full(n, -1e3), np.full(n, 1e3)
    H, g, L, x = np.zeros((n, n)), np.zeros(n), np.zeros((n, n)), np.zeros(n)
    args = (diag, 0.0, np.zeros(n - 6), q, qj_idx, -lim, lim, lim * 10, lb, ub, H, g, L, x)
    assert assemble_and_solve(A, sw, e, *args) == 1
    W = np.diag(sw)
    np.testing.assert_allclose(H, (W @ A).T @ (W @ A) + np.diag(diag), rtol=1e-12)
    np.testing.assert_allclose(H @ x, -g, rtol=1e-9, atol=1e-15)
    e[4] = np.nan
    assert assemble_and_solve(A, sw, e, *args) == -1


@pytest.mark.parametrize("n", [1, 4, 7, 20, 23])
def test_minimizer_equals_numpy_on_random_problems(n):
    """Every size (the four-entry blocks of H and their remainder): H, g equal the numpy
    normal equations to rounding, x solves them, and the box is reported."""
    rng = np.random.default_rng(n)
    m = 21
    A, sw, e = rng.normal(size=(m, n)), rng.uniform(0.1, 30.0, m), rng.normal(size=m) * 1e-2
    diag = rng.uniform(1e-4, 1e-2, n)
    nj = max(n - 6, 0)
    q, qj_idx = rng.normal(size=7 + nj) * 0.1, np.arange(7, 7 + nj)
    q_post, wk = rng.normal(size=nj) * 0.1, 0.7
    lo, hi = np.full(nj, -1.0), np.full(nj, 1.0)
    lb, ub = np.full(n, -1e3), np.full(n, 1e3)
    H, g, L, x = np.zeros((n, n)), np.zeros(n), np.zeros((n, n)), np.zeros(n)
    code = assemble_and_solve(A, sw, e, diag, wk, q_post, q, qj_idx, lo, hi, np.full(nj, 1e3), lb, ub, H, g, L, x)
    WA = sw[:, None] * A
    g_ref = -(WA.T @ (sw * e))
    g_ref[n - nj :] -= wk * (q_post - q[qj_idx])
    np.testing.assert_allclose(H, WA.T @ WA + np.diag(diag), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(g, g_ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x, np.linalg.solve(H, -g), rtol=1e-8, atol=1e-12)
    assert code == (1 if np.all((lb <= x) & (x <= ub)) else 0)


@pytest.mark.parametrize("compiled_kernels", [True, False])
def test_qp_tick_is_the_kernels_in_turn(compiled_kernels):
    """One tick's kernel: the frames' Jacobian rows, the task errors (scaled by the row
    gains), the minimizer and, inside the box, the task norms — the same floats as the
    kernels called one by one; a rotation beyond π/2 is reported before anything is
    solved."""
    from walking_control import wbc_kernels as wk

    tick, rows, errors, solve, norms = (
        (wk.qp_tick, wk.frame_rows, wk.task_errors, wk.assemble_and_solve, wk.task_norms)
        if compiled_kernels
        else (wk._qp_tick, wk._frame_rows, wk._task_errors, wk._assemble_and_solve, wk._task_norms)
    )
    rng = np.random.default_rng(11)
    m, n = 21, 20
    X = [pin.SE3(pin.exp3(rng.normal(size=3) * 0.1), rng.normal(size=3) * 0.01) for _ in range(6)]
    poses = [x.homogeneous for x in X]
    R_up = pin.exp3(np.array([0.0, 0.0, 0.2]))
    com_ref, com = np.array([0.01, 0.0, 0.8]), np.array([0.0, 0.002, 0.79])
    k_rows = rng.uniform(0.5, 1.0, m)
    A, sw = rng.normal(size=(m, n)), rng.uniform(0.1, 30.0, m)
    nj = n - 6
    q, qj_idx = rng.normal(size=7 + nj) * 0.1, np.arange(7, 7 + nj)
    fixed = (np.full(n, 1e-3), 0.7, rng.normal(size=nj) * 0.1, q, qj_idx, np.full(nj, -1.0), np.full(nj, 1.0))
    starts = np.array([0, 3, 9, 15])

    def buffers():
        return (np.full(nj, 1e3), np.full(n, -1e3), np.full(n, 1e3), np.zeros((n, n)), np.zeros(n))

    e, (vdt, lb, ub, H, g), L, x = np.zeros(m), buffers(), np.zeros((n, n)), np.zeros(n)
    err, res, ax = np.zeros(4), np.zeros(4), np.zeros(m)
    J, cols = rng.normal(size=(6, n)), (rng.uniform(size=(4, n)) < 0.7).astype(float)
    frames = (poses[0], poses[2], poses[4], poses[5])  # the four task frames' poses
    A1 = A.copy()

    def run_tick():  # the kernel on this test's buffers (poses read when called)
        return tick(
            J,
            cols,
            e,
            com_ref,
            com,
            *poses,
            R_up,
            k_rows,
            True,
            A,
            sw,
            *fixed,
            vdt,
            lb,
            ub,
            H,
            g,
            L,
            x,
            starts,
            err,
            res,
            ax,
        )

    got = run_tick()
    rows(J, *frames, cols, A1)
    assert A.tolist() == A1.tolist()
    e1, (vdt1, lb1, ub1, H1, g1), L1, x1 = np.zeros(m), buffers(), np.zeros((n, n)), np.zeros(n)
    assert errors(e1, com_ref, com, *poses, R_up) == 0
    e1 *= k_rows
    code = solve(A, sw, e1, *fixed, vdt1, lb1, ub1, H1, g1, L1, x1)
    assert got == (0, code) and code == 1
    err1, res1, ax1 = np.zeros(4), np.zeros(4), np.zeros(m)
    norms(A, x1, e1, starts, err1, res1, ax1)
    for a, b in ((e, e1), (H, H1), (g, g1), (x, x1), (err, err1), (res, res1), (ax, ax1)):
        assert a.tolist() == b.tolist()
    poses[5] = pin.SE3(pin.exp3(np.array([3.0, 0.0, 0.0])), np.zeros(3)).homogeneous  # the torso upside down
    x[:] = 7.0
    got = run_tick()
    assert got == (8, 0) and x.tolist() == [7.0] * n


@pytest.mark.parametrize("compiled_kernels", [True, False])
def test_frame_rows_equal_pinocchio_local_frame_jacobians(compiled_kernels):
    """On the whole-body QP's reduced model at a random configuration: the feet's rows are
    Pinocchio's LOCAL frame Jacobians, the pelvis' and the torso's their angular rows."""
    from walking_control import wbc_kernels as wk
    from walking_control.robot_model import build_pinocchio_model, half_sitting_q, load_robot_table
    from walking_control.wbc import WholeBodyQP

    model = build_pinocchio_model()
    qp = WholeBodyQP(model, half_sitting_q(model, load_robot_table()))
    rm, rd = qp._rmodel, qp._rdata
    rng = np.random.default_rng(4)
    q = pin.randomConfiguration(rm, -0.5 * np.ones(rm.nq), 0.5 * np.ones(rm.nq))
    q[3:7] = pin.Quaternion(pin.exp3(rng.normal(size=3) * 0.3)).coeffs()
    pin.computeJointJacobians(rm, rd, q)
    keys = ("right", "left", "pelvis", "torso")
    poses = [pin.updateFramePlacement(rm, rd, qp._rfid[k]).homogeneous for k in keys]
    A = np.full((21, rm.nv), np.nan)
    (wk.frame_rows if compiled_kernels else wk._frame_rows)(rd.J, *poses, qp._cols, A)
    LOCAL = pin.ReferenceFrame.LOCAL
    want = [pin.getFrameJacobian(rm, rd, qp._rfid[k], LOCAL) for k in keys]
    np.testing.assert_allclose(A[3:9], want[0], rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(A[9:15], want[1], rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(A[15:18], want[2][3:6], rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(A[18:21], want[3][3:6], rtol=0.0, atol=1e-14)
    assert np.isnan(A[0:3]).all()  # the CoM rows are not its
    assert np.count_nonzero(A[3:9].any(axis=0)) == 12  # a leg and the free flyer
