"""ZMP-force distribution: split identities, optimality, projections, yawed feet."""

import math

import numpy as np
import pytest
from scipy.optimize import NonlinearConstraint, minimize

from walking_control.distribution import (
    DistributionConfig,
    ForceDistributor,
    split_double_support,
)

L, W = 0.224, 0.13


def _rot(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def _random_scene(rng):
    p_R = rng.uniform(-1, 1, 2)
    ang = rng.uniform(-math.pi, math.pi)
    dist = rng.uniform(0.12, 0.35)
    p_L = p_R + dist * np.array([math.cos(ang), math.sin(ang)])
    u = (p_L - p_R) / dist
    n = np.array([-u[1], u[0]])
    zmp = p_R + rng.uniform(0.05, 0.95) * (p_L - p_R) + rng.uniform(-0.06, 0.06) * n
    return zmp, p_R, p_L


def test_split_satisfies_force_and_zmp_equations_and_perpendicular_lines():
    rng = np.random.default_rng(1)
    for _ in range(200):
        zmp, p_R, p_L = _random_scene(rng)
        T = rng.uniform(100, 600)
        fz_R, fz_L, cop_R, cop_L = split_double_support(zmp, p_R, p_L, T)
        assert fz_R + fz_L == pytest.approx(T, rel=1e-12)
        np.testing.assert_allclose(fz_R * (cop_R - zmp) + fz_L * (cop_L - zmp), 0.0, atol=1e-9 * T)
        d = p_L - p_R
        assert abs((cop_R - p_R) @ d) < 1e-12  # on (R)
        assert abs((cop_L - p_L) @ d) < 1e-12  # on (L)
        # equal moments about the feet line: each foot carries half
        np.testing.assert_allclose(fz_R * (cop_R - p_R), fz_L * (cop_L - p_L), atol=1e-9 * T)


def test_split_matches_the_papers_formulas():
    p_R, p_L, zmp = np.array([0.0, -0.085]), np.array([0.05, 0.085]), np.array([0.03, 0.02])
    T = 39 * 9.81
    fz_R, fz_L, cop_R, cop_L = split_double_support(zmp, p_R, p_L, T)
    d = p_L - p_R
    P0 = p_R + ((zmp - p_R) @ d) / (d @ d) * d
    N = 0.5 * (p_R + p_L)
    assert fz_L == pytest.approx(T * np.linalg.norm(P0 - p_R) / np.linalg.norm(d), rel=1e-12)
    np.testing.assert_allclose(cop_L, N + (zmp - p_R) * np.linalg.norm(N - p_R) / np.linalg.norm(P0 - p_R), atol=1e-12)
    np.testing.assert_allclose(cop_R, N + (zmp - p_L) * np.linalg.norm(N - p_L) / np.linalg.norm(P0 - p_L), atol=1e-12)


def test_split_minimizes_sum_of_squared_ankle_torques_against_a_numeric_qp():
    rng = np.random.default_rng(2)
    for _ in range(25):
        zmp, p_R, p_L = _random_scene(rng)
        T = 39 * 9.81

        # variables (scaled by T): F_L, and the ankle moments m_i = F_i (CoP_i - P_i)
        # (2 each): a convex QP, solved numerically
        def cons(v):
            fL, mR, mL = v[0], v[1:3], v[3:5]
            return (1 - fL) * p_R + mR + fL * p_L + mL - zmp  # noqa: B023 (used in this iteration): the ZMP equation / T

        res = minimize(
            lambda v: v[1:] @ v[1:],
            np.r_[0.5, 0, 0, 0, 0],
            jac=lambda v: np.r_[0.0, 2 * v[1:]],
            hess=lambda v: np.diag([0.0, 2, 2, 2, 2]),
            constraints=[
                NonlinearConstraint(
                    cons,
                    0.0,
                    0.0,
                    jac=lambda v: np.column_stack([p_L - p_R, np.eye(2), np.eye(2)]),  # noqa: B023 (used in this iteration)
                    hess=lambda v, w: np.zeros((5, 5)),
                )
            ],
            method="trust-constr",
            options={"gtol": 1e-12, "xtol": 1e-14, "maxiter": 2000},
        )
        assert res.constr_violation < 1e-10
        fz_R, fz_L, cop_R, cop_L = split_double_support(zmp, p_R, p_L, T)
        ours = np.sum((fz_R * (cop_R - p_R)) ** 2) + np.sum((fz_L * (cop_L - p_L)) ** 2)
        assert ours / T**2 <= res.fun * (1 + 1e-6) + 1e-12
        assert fz_L / T == pytest.approx(res.x[0], abs=1e-6)


def test_distributor_keeps_zmp_equation_and_cops_on_their_feet():
    rng = np.random.default_rng(5)
    dist = ForceDistributor()
    M, g, w2 = 39.0, 9.81, 9.81 / 0.78
    for _ in range(300):
        pose_R = np.array([*rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.4, 0.4)])
        pose_L = pose_R + np.array(
            [*(_rot(pose_R[2]) @ [rng.uniform(-0.2, 0.2), rng.uniform(0.12, 0.3)]), rng.uniform(-0.3, 0.3)]
        )
        zmp_cmd = pose_R[:2] + rng.uniform(-0.3, 0.4, 2)
        com = zmp_cmd + rng.uniform(-0.05, 0.05, 2)
        r = dist.distribute(zmp_cmd, com, "dsp", None, pose_R, pose_L)
        assert r.fz.sum() == pytest.approx(M * g, rel=1e-12)
        assert np.all(r.fz >= 0)
        np.testing.assert_allclose(r.fz[0] * (r.cop_R - r.zmp) + r.fz[1] * (r.cop_L - r.zmp), 0, atol=1e-9)
        for cop, pose, _fz in ((r.cop_R, pose_R, r.fz[0]), (r.cop_L, pose_L, r.fz[1])):
            loc = _rot(-pose[2]) @ (cop - pose[:2])
            assert abs(loc[0]) <= L / 2 + 1e-9 and abs(loc[1]) <= W / 2 + 1e-9
        # tangential forces: same ratio as the vertical ones, summing to the LIPM force
        F = M * np.array([*(w2 * (com - r.zmp)), g])
        np.testing.assert_allclose(r.force_R + r.force_L, F, atol=1e-9)
        if r.fz[0] > 0:
            np.testing.assert_allclose(r.force_R[:2] / r.fz[0], F[:2] / F[2], atol=1e-12)
        # sole-frame targets: rotate back to the world and they match
        for mu, force, cop, pose in ((r.mu_R, r.force_R, r.cop_R, pose_R), (r.mu_L, r.force_L, r.cop_L, pose_L)):
            np.testing.assert_allclose(_rot(pose[2]) @ mu[:2], force[:2], atol=1e-9)
            np.testing.assert_allclose(pose[:2] + _rot(pose[2]) @ mu[3:5], cop, atol=1e-12)
            assert mu[2] == force[2] and mu[5] == 0.0


def test_distributor_equals_paper_split_when_it_is_feasible():
    dist = ForceDistributor()
    pose_R, pose_L = np.array([0.0, -0.085, 0.0]), np.array([0.0, 0.085, 0.0])
    zmp = np.array([0.02, 0.01])  # near the middle: the unconstrained CoPs are inside
    r = dist.distribute(zmp, zmp, "dsp", None, pose_R, pose_L)
    fz_R, fz_L, cop_R, cop_L = split_double_support(zmp, pose_R[:2], pose_L[:2], 39 * 9.81)
    assert not r.projected and r.support == "both"
    np.testing.assert_allclose(r.fz, [fz_R, fz_L], rtol=1e-12)
    np.testing.assert_allclose(r.cop_R, cop_R, atol=1e-12)
    np.testing.assert_allclose(r.cop_L, cop_L, atol=1e-12)


def test_distributor_ssp_and_beyond_perpendicular_puts_all_weight_on_one_foot():
    dist = ForceDistributor()
    pose_R, pose_L = np.array([0.0, -0.085, 0.0]), np.array([0.0, 0.085, 0.0])
    r = dist.distribute([0.0, -0.2], [0.0, -0.1], "dsp", None, pose_R, pose_L)
    assert r.support == "right" and r.fz[1] == 0 and not r.loaded_L
    np.testing.assert_allclose(r.zmp, [0.0, -0.085 - W / 2])
    r = dist.distribute([0.05, 0.3], [0.0, 0.0], "ssp", "right", pose_R, pose_L)
    assert r.support == "right" and r.fz[0] == pytest.approx(39 * 9.81)
    np.testing.assert_allclose(r.zmp, [0.05, -0.085 + W / 2])
    np.testing.assert_allclose(r.mu_L, 0.0)


def test_translating_and_yawing_the_scene_rotates_the_result():
    rng = np.random.default_rng(6)
    dist = ForceDistributor()
    for _ in range(30):
        pose_R = np.array([0.0, -0.085, 0.05])
        pose_L = np.array([0.07, 0.09, -0.1])
        zmp, com = rng.uniform(-0.1, 0.15, 2), rng.uniform(-0.05, 0.1, 2)
        a, tr = rng.uniform(-math.pi, math.pi), rng.uniform(-2, 2, 2)
        Rm = _rot(a)

        def move(p):
            return tr + Rm @ p  # noqa: B023 (called within the iteration that defines it)

        def movepose(P):
            return np.array([*move(P[:2]), P[2] + a])  # noqa: B023 (called within the iteration that defines it)

        r0 = dist.distribute(zmp, com, "dsp", None, pose_R, pose_L)
        r1 = dist.distribute(move(zmp), move(com), "dsp", None, movepose(pose_R), movepose(pose_L))
        np.testing.assert_allclose(r1.fz, r0.fz, rtol=1e-9)
        np.testing.assert_allclose(r1.cop_R, move(r0.cop_R), atol=1e-9)
        np.testing.assert_allclose(r1.cop_L, move(r0.cop_L), atol=1e-9)
        np.testing.assert_allclose(r1.mu_R, r0.mu_R, atol=1e-8)  # sole-frame targets unchanged
        np.testing.assert_allclose(r1.mu_L, r0.mu_L, atol=1e-8)


def test_bad_input_gives_clear_errors():
    dist = ForceDistributor()
    with pytest.raises(ValueError, match="zmp_cmd must be finite"):
        dist.distribute([np.nan, 0], [0, 0], "dsp", None, [0, -0.1, 0], [0, 0.1, 0])
    arrays = [np.zeros(2), np.zeros(2), np.array([0, -0.1, 0]), np.array([0, 0.1, np.inf])]
    with pytest.raises(ValueError, match="pose_L must be finite"):  # float arrays: the kernel's test
        dist.distribute(arrays[0], arrays[1], "dsp", None, arrays[2], arrays[3])
    with pytest.raises(ValueError, match="phase"):
        dist.distribute([0, 0], [0, 0], "flight", None, [0, -0.1, 0], [0, 0.1, 0])
    # feet 1 cm apart are handled as single support on the stance foot, which must be named
    with pytest.raises(ValueError, match="stance foot must be one of"):
        dist.distribute([0, 0], [0, 0], "dsp", None, [0, 0, 0], [0.01, 0, 0])
    with pytest.raises(ValueError, match="coincide"):
        split_double_support([0, 0], [0, 0], [0, 0], 100.0)
    with pytest.raises(ValueError, match="margin"):
        ForceDistributor(DistributionConfig(margin=0.1))


def test_a_negative_total_force_is_refused():
    # the ground only pushes: a negative total F_z would give negative forces on both feet
    with pytest.raises(
        ValueError, match=r"total_fz must be a finite force >= 0 N \(the ground only pushes\), got -380.0"
    ):
        split_double_support([0, 0], [0, -0.085], [0, 0.085], -380.0)
    fz_R, fz_L, _, _ = split_double_support([0, 0], [0, -0.085], [0, 0.085], 0.0)
    assert fz_R == fz_L == 0.0


def test_feet_closer_than_the_minimum_degrade_to_single_support_instead_of_raising():
    d = ForceDistributor(DistributionConfig())
    pose_R, pose_L = (0.1, 0.0, 0.0), (0.1 + 0.02, 0.01, 0.0)  # 2.2 cm apart: no feet line
    r = d.distribute((0.11, 0.0), (0.11, 0.0), "dsp", "left", pose_R, pose_L)
    assert r.degenerate and r.support == "left"
    assert r.fz[1] == pytest.approx(39.0 * 9.81) and r.fz[0] == 0.0
    assert np.all(np.isfinite(r.mu_L)) and np.all(np.isfinite(r.mu_R))
    assert not d.distribute((0.0, 0.0), (0.0, 0.0), "dsp", "left", (0, -0.085, 0), (0, 0.085, 0)).degenerate


def test_distribute_feet_is_distribute_of_the_references_poses():
    """The feet references (x, y, z, yaw) give the distribution of their (x, y, yaw)
    poses, field for field, in DSP and SSP and for lists (the checked path); bad
    references give the same clear errors."""
    rng = np.random.default_rng(4)
    dist = ForceDistributor()
    for phase, stance in (("dsp", "right"), ("dsp", "left"), ("ssp", "right"), ("ssp", "left")):
        for _ in range(20):
            fR = np.array([0.0, -0.09, 0.0, 0.0]) + rng.normal(size=4) * [0.05, 0.01, 0.01, 0.2]
            fL = np.array([0.1, 0.09, 0.0, 0.0]) + rng.normal(size=4) * [0.05, 0.01, 0.01, 0.2]
            zmp, com = rng.normal(size=2) * 0.1, rng.normal(size=2) * 0.05
            want = dist.distribute(zmp, com, phase, stance, fR[[0, 1, 3]], fL[[0, 1, 3]])
            for got in (
                dist.distribute_feet(zmp, com, phase, stance, fR, fL),
                dist.distribute_feet(zmp.tolist(), com, phase, stance, fR.tolist(), fL.tolist()),
            ):
                for name in ("zmp", "fz", "cop_R", "cop_L", "force_R", "force_L", "mu_R", "mu_L"):
                    assert getattr(got, name).tolist() == getattr(want, name).tolist(), name
                assert (got.support, got.projected, got.degenerate) == (want.support, want.projected, want.degenerate)
    with pytest.raises(ValueError, match="pose_L must be finite"):  # float arrays: the kernel's test
        dist.distribute_feet(
            np.zeros(2), np.zeros(2), "dsp", None, np.array([0, -0.1, 0, 0.0]), np.array([0, 0.1, 0, np.inf])
        )
    with pytest.raises(ValueError, match="foot_R must be a foot reference"):
        dist.distribute_feet([0, 0], [0, 0], "dsp", None, [0, -0.1, 0], [0, 0.1, 0, 0])
    with pytest.raises(ValueError, match="phase"):
        dist.distribute_feet([0, 0], [0, 0], "flight", None, [0, -0.1, 0, 0], [0, 0.1, 0, 0])


def test_distribute_feet_with_h_top_adds_the_top_face_mu_of_the_same_distribution():
    """Given the foam's thickness, ``mu_top`` is ``top_face`` of the result's μ_R, μ_L
    (bit for bit, for arrays and for lists: the checked path), the other fields as
    without it; without it, ``mu_top`` is None; a bad stance still raises."""
    from walking_control.distribution_kernels import top_face

    rng = np.random.default_rng(5)
    dist = ForceDistributor()
    for phase, stance in (("dsp", "right"), ("ssp", "right"), ("ssp", "left")):
        for h in (0.02, 0.035):
            fR = np.array([0.0, -0.09, 0.0, 0.0]) + rng.normal(size=4) * [0.05, 0.01, 0.01, 0.2]
            fL = np.array([0.1, 0.09, 0.0, 0.0]) + rng.normal(size=4) * [0.05, 0.01, 0.01, 0.2]
            zmp, com = rng.normal(size=2) * 0.1, rng.normal(size=2) * 0.05
            plain = dist.distribute_feet(zmp, com, phase, stance, fR, fL)
            assert plain.mu_top is None
            want = np.empty((2, 6))
            top_face(plain.mu_R, plain.mu_L, h, want)
            assert want.tolist() != [plain.mu_R.tolist(), plain.mu_L.tolist()]  # a CoP moved
            for got in (
                dist.distribute_feet(zmp, com, phase, stance, fR, fL, h),
                dist.distribute_feet(zmp.tolist(), com, phase, stance, fR.tolist(), fL.tolist(), h),
            ):
                assert got.mu_top.tolist() == want.tolist()
                for name in ("zmp", "fz", "cop_R", "cop_L", "mu_R", "mu_L"):
                    assert getattr(got, name).tolist() == getattr(plain, name).tolist(), name
    with pytest.raises(ValueError, match="stance foot"):
        dist.distribute_feet(np.zeros(2), np.zeros(2), "ssp", None, fR, fL, 0.02)


def test_every_result_field_is_its_slot_of_the_row():
    """The arrays are the kernel row's SLOTS, the flags read from it (F_z > 0 loads)."""
    from walking_control.distribution_kernels import SLOTS

    dist = ForceDistributor()
    for zmp, phase in (((0.3, 0.0), "ssp"), ((0.02, 0.01), "dsp"), ((0.0, -0.3), "dsp")):
        r = dist.distribute(zmp, (0.0, 0.0), phase, "right", (0.0, -0.09, 0.1), (0.05, 0.09, -0.1))
        for name in ("zmp", "fz", "cop_R", "cop_L", "force_R", "force_L", "mu_R", "mu_L"):
            a, b = SLOTS[name]
            assert getattr(r, name).tolist() == r.row[a:b].tolist(), name
        assert r.projected is bool(r.row[SLOTS["projected"][0]]) and r.degenerate is bool(r.row[27])
        assert (r.loaded_R, r.loaded_L) == (bool(r.fz[0] > 0.0), bool(r.fz[1] > 0.0))
    assert r.projected and not r.loaded_L and r.support == "right"
