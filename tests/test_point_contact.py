"""cosim.point_contact (and its compiled kernel): the contact law of the point soles,
its tangents, friction, the Maxwell branch and the terrain sampling."""

import dataclasses

import numpy as np
import pytest

from cosim.point_contact import PointSoleContact
from cosim.soles import bed_sole, rigid_sole
from cosim.terrain import as_height_field
from cosim.zyx_angles import rotation_zyx
from sole_fem.ground import GravelGround


def _pose(dx):
    """Sole-frame pose (R (1,3,3), p (1,3)) from a 6-vector [p; small rotation]."""
    return rotation_zyx(dx[5], dx[4], dx[3])[None], np.asarray(dx[:3], float)[None]


@pytest.mark.parametrize("compiled", [False, True])
def test_static_compression_and_tilt(bed, sole_model, compiled):
    """Pressing the bed down by 1 mm gives K_zz·1 mm; a small pitch gives K_ryry·θ."""
    c = PointSoleContact(bed, as_height_field("flat"), n_feet=1, compiled=compiled)
    z = np.zeros((1, 3))
    H = sole_model.thickness
    R, p = _pose([0, 0, H - 1e-3, 0, 0, 0])
    r = c.evaluate(R, p, z, z, update=True)
    np.testing.assert_allclose(r.wrench[0], [0, 0, sole_model.K6[2, 2] * 1e-3, 0, 0, 0], atol=1e-6)
    np.testing.assert_allclose(r.cop[0], [0, 0, -1e-3], atol=1e-9)
    c.reset()
    th = 2e-3  # rad, small enough that no point lifts off at 1 mm compression
    R, p = _pose([0, 0, H - 1e-3, 0, th, 0])
    r = c.evaluate(R, p, z, z, update=True)
    assert r.active.all()
    # restoring pitch moment of the normal springs ≈ -(K_ryry - lever part) θ
    K = bed.stiffness6()
    assert r.wrench[0, 4] == pytest.approx(-(K[4, 4] - bed.meta["z_t"] ** 2 * K[0, 0]) * th, rel=0.02)


@pytest.mark.parametrize("terrain", ["flat", "gravel"])
@pytest.mark.parametrize("compiled", [False, True])
def test_tangent_matches_finite_differences(bed, terrain, compiled):
    """K and D of PointContactResult are the derivatives of the wrench (anchors fixed).
    The tangent of a slipping patch has no tangential part (by design); on gravel a
    patch whose corner barely touches a stone carries so little normal force that any
    shear slips it, so the friction coefficient is raised until every patch sticks."""

    g = GravelGround(seed=3, extent=(-0.2, 0.2, -0.2, 0.2))
    hf = as_height_field("flat" if terrain == "flat" else g)
    z0 = 0.0 if terrain == "flat" else g.z
    c = PointSoleContact(dataclasses.replace(bed, mu=1e6), hf, n_feet=1, compiled=compiled)
    x0 = np.array([0.003, -0.002, z0 + bed.thickness - 0.003, 0.004, -0.003, 0.01])
    R, p = _pose(x0)
    v0 = np.array([[1e-3, -2e-3, -5e-4]])
    w0 = np.array([[2e-3, 1e-3, -3e-3]])
    c.evaluate(R, p, v0, w0, update=True)  # place anchors
    shift = np.array([1e-5, 5e-6, 0])  # small: every loaded point keeps sticking
    r = c.evaluate(R, p + shift, v0, w0, update=False)
    assert r.active.sum() > 5
    x1 = x0 + np.r_[shift, 0, 0, 0]

    def wrench_at(dx, dv):
        # rotation perturbation about world axes: R = exp(dθ) R1
        Rr = rotation_zyx(dx[5], dx[4], dx[3]) @ _pose(x1)[0][0]
        return c.evaluate(
            Rr[None], _pose(x1)[1] + dx[None, :3], v0 + dv[None, :3], w0 + dv[None, 3:], update=False, linearize=False
        ).wrench[0]

    Kfd = np.zeros((6, 6))
    Dfd = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1e-8
        Kfd[:, j] = -(wrench_at(e, np.zeros(6)) - wrench_at(-e, np.zeros(6))) / 2e-8
        e[j] = 1e-5
        Dfd[:, j] = -(wrench_at(np.zeros(6), e) - wrench_at(np.zeros(6), -e)) / 2e-5
    scale = np.abs(r.K[0]).max()
    # the tangent ignores the terrain curvature: exact on flat ground, close on gravel
    tol = 1e-4 if terrain == "flat" else 0.05
    assert np.abs(Kfd - r.K[0]).max() < tol * scale
    np.testing.assert_allclose(Dfd, r.D[0], atol=1e-6 * np.abs(r.D[0]).max())


def test_friction_sticks_then_slips(bed, sole_model):
    """Below mu·F_z the sole sticks (force = shear stiffness × displacement); beyond,
    the tangential force saturates at mu·F_z and the anchors move with the foot."""
    c = PointSoleContact(bed, as_height_field("flat"), n_feet=1, compiled=False)
    z = np.zeros((1, 3))
    H = sole_model.thickness
    R, p = _pose([0, 0, H - 5e-4, 0, 0, 0])
    r0 = c.evaluate(R, p, z, z, update=True)
    fz = r0.wrench[0, 2]
    kx = bed.k_t.sum()
    small = 1e-5
    r = c.evaluate(R, p + [[small, 0, 0]], z, z, update=True)
    assert r.wrench[0, 0] == pytest.approx(-kx * small, rel=1e-6)
    big = 0.01  # 10 mm: far beyond mu F_z / k_x
    r = c.evaluate(R, p + [[big, 0, 0]], z, z, update=True)
    assert r.wrench[0, 0] == pytest.approx(-bed.mu * fz, rel=1e-9)
    # after slipping, the anchors sit where the springs give mu F_z: moving back a
    # little sticks again and unloads the springs
    r = c.evaluate(R, p + [[big - small, 0, 0]], z, z, update=True)
    assert r.wrench[0, 0] == pytest.approx(-bed.mu * fz + kx * small, rel=1e-9)
    # lifted off: no force, anchors cleared
    R, p = _pose([0, 0, H + 1e-3, 0, 0, 0])
    r = c.evaluate(R, p, z, z, update=True)
    np.testing.assert_array_equal(r.wrench, 0.0)
    assert np.isnan(c.anchors).all() and np.isnan(r.cop).all()


@pytest.mark.parametrize("terrain", ["flat", "gravel"])
def test_compiled_kernel_equals_numpy(bed, terrain):
    g = GravelGround(seed=1, extent=(-0.3, 0.3, -0.3, 0.3))
    hf = as_height_field("flat" if terrain == "flat" else g)
    dz = 0.0 if terrain == "flat" else g.z - 0.002
    rng = np.random.default_rng(0)
    for sole in (bed, rigid_sole()):
        a = PointSoleContact(sole, hf, compiled=False)
        b = PointSoleContact(sole, hf, compiled=True)
        R = np.stack([rotation_zyx(*rng.normal(0, 0.02, 3)) for _ in range(2)])
        p = np.array([[0.01, -0.08, sole.thickness - 0.002 + dz], [0.0, 0.09, sole.thickness - 0.0005 + dz]])
        v = rng.normal(0, 0.01, (2, 3))
        w = rng.normal(0, 0.05, (2, 3))
        for k in range(3):
            # the feet rise 0.5 mm per 1-ms update (0.5 m/s): the bed's Maxwell branch
            # unloads, some points leave, the rest stay loaded
            ra = a.evaluate(R, p + 0.0005 * k, v, w, update=True)
            rb = b.evaluate(R, p + 0.0005 * k, v, w, update=True)
            assert ra.active.any()
            np.testing.assert_array_equal(ra.active, rb.active)
            for name in ("wrench", "K", "D", "points", "forces", "cop"):
                x, y = getattr(ra, name), getattr(rb, name)
                np.testing.assert_allclose(x, y, rtol=1e-10, atol=1e-10 * np.nanmax(np.abs(x)), err_msg=name)
            np.testing.assert_allclose(a.anchors, b.anchors, atol=1e-14)
            np.testing.assert_allclose(a.branch, b.branch, rtol=1e-12, atol=1e-12)
            np.testing.assert_array_equal(np.isnan(a.depth_prev), np.isnan(b.depth_prev))


def test_maxwell_branch_relaxes_to_the_static_stiffness(bed, sole_model):
    """A sudden 0.5 mm extra compression first meets k_n + b per point (the branch),
    then relaxes with τ_m to the calibrated static K_zz (the FEM's K6 is static)."""
    c = PointSoleContact(bed, as_height_field("flat"), n_feet=1, step_size=1e-3)
    z = np.zeros((1, 3))
    H = sole_model.thickness
    R, p = _pose([0, 0, H - 5e-4, 0, 0, 0])
    for _ in range(1000):  # 1 s = 10 τ_m at 0.5 mm: relaxed
        r = c.evaluate(R, p, z, z, update=True)
    Kzz = bed.stiffness6()[2, 2]
    assert r.wrench[0, 2] == pytest.approx(Kzz * 5e-4, rel=1e-4)
    R, p = _pose([0, 0, H - 1e-3, 0, 0, 0])
    r = c.evaluate(R, p, z, z, update=True)
    b = bed.k_m.sum() * bed.tau_m * (1 - np.exp(-1e-3 / bed.tau_m)) / 1e-3
    assert r.wrench[0, 2] == pytest.approx(Kzz * 5e-4 + (Kzz + b) * 5e-4, rel=1e-4)
    assert r.K[0, 2, 2] == pytest.approx(Kzz + b, rel=1e-9)
    for _ in range(1000):
        r = c.evaluate(R, p, z, z, update=True)
    assert r.wrench[0, 2] == pytest.approx(Kzz * 1e-3, rel=1e-4)


@pytest.mark.parametrize("omega", [5.0, 20.0])
def test_roll_loss_factor_in_the_rocking_band(bed, sole_model, omega):
    """Roll the preloaded bed sinusoidally (θ0 = 5 mrad at 1 mm compression: every
    point stays loaded and sticking) at the body-roll (~5 rad/s) and foot-to-foot
    rocking (~20 rad/s) frequencies, stepping the contact at h = 1 ms like the
    simulation; fit the roll moment M = -(K' θ + K''/ω θ̇) over the third cycle.
    The measured loss factor K''/K' matches the standard-linear-solid prediction
    (normal springs: Maxwell branch + damper; tangential springs at the shear-centre
    lever: damper) and is foam-like (≥ 0.1)."""
    from sole_fem.calibration import loss_factor

    h = 1e-3
    c = PointSoleContact(bed, as_height_field("flat"), n_feet=1, step_size=h)
    H = sole_model.thickness
    th0 = 5e-3
    z = np.zeros((1, 3))
    R, p = _pose([0, 0, H - 1e-3, 0, 0, 0])
    for _ in range(1000):  # preload and relax
        c.evaluate(R, p, z, z, update=True)
    T = 2 * np.pi / omega
    n = int(round(3 * T / h))
    ts = np.arange(n) * h
    M = np.empty(n)
    for k, t in enumerate(ts):
        th, thd = th0 * np.sin(omega * t), th0 * omega * np.cos(omega * t)
        R, p = _pose([0, 0, H - 1e-3, th, 0, 0])
        r = c.evaluate(R, p, z, np.array([[thd, 0.0, 0.0]]), update=True)
        assert r.active.all()
        M[k] = r.wrench[0, 3]
    last = ts >= 2 * T
    A = np.column_stack([np.sin(omega * ts[last]), np.cos(omega * ts[last])]) * th0
    (ks, kl), *_ = np.linalg.lstsq(A, -M[last], rcond=None)
    eta = kl / ks
    # prediction: normal part Σ k_n y² with the SLS, tangential part z_t² Σ k_t with τ
    # (each patch's contact integrated over its area adds the patch's second moment)
    Kn = np.sum(bed.k_n * (bed.p_normal[:, 1] ** 2 + bed.rule.second_moments()[1]))
    Kt = bed.meta["z_t"] ** 2 * bed.k_t.sum()
    x = omega * bed.tau_m
    beta = bed.k_m[0] / bed.k_n[0]
    tau = bed.meta["tau"]
    re = Kn * (1 + beta * x * x / (1 + x * x)) + Kt
    im = Kn * (beta * x / (1 + x * x) + tau * omega) + Kt * tau * omega
    assert ks == pytest.approx(re, rel=0.02)
    assert eta == pytest.approx(im / re, rel=0.05)
    assert eta >= 0.1
    # the normal springs alone carry the SLS loss factor of sole_fem.calibration
    assert im / re == pytest.approx(float(loss_factor(omega, tau, beta, bed.tau_m)), rel=0.1)


@pytest.mark.parametrize("seed", [0, 3])
def test_gravel_contact_converges_in_the_terrain_sampling(sole_model, seed):
    """Each bed patch's contact is the integral of the foam's response over its
    18.7 × 18.6 mm cell (cosim.patch_quadrature). On a stone bed, at the nominal load,
    level, tilted 20 mrad in pitch and in roll, and shifted by half a patch
    (cosim.bed_gravel_convergence, two sites): the per-foot force, moment (at the
    sole-frame origin, relative to F_z L/2, the largest moment the foot carries) and
    CoP at the default 5 × 5 sub-points are within 2 % / 1 mm of 10 × 10, with the
    same 84 patches. The point contact of one sample per patch (1 × 1) was far from
    converged. (All 20 beds of data/results/bed_gravel_convergence; on the former 1 mm
    terrain grid 3 of them missed it.)"""
    from cosim.bed_gravel_convergence import POSES, SITES, within_aim, worst, worst_rows
    from cosim.soles import BED_SUBDIVISIONS

    n = BED_SUBDIVISIONS[0]
    assert BED_SUBDIVISIONS == (5, 5)
    assert len({bed_sole(sole_model, n_sub=(k, k)).n_points for k in (1, 2, n, 2 * n)}) == 1  # same patches
    rows = worst_rows(sole_model, seed, subsamples=(1, n))
    assert len(rows) == 2 * SITES * len(POSES)
    for r in rows:
        assert r["fine_fz_N"] == pytest.approx(sole_model.fz0, rel=1e-6)
    w = worst(rows, n)
    assert within_aim(w) and w["force_rel"] < 0.02 and w["moment_rel"] < 0.02 and w["cop_m"] < 1e-3, w
    w1 = worst(rows, 1)
    assert w1["force_rel"] > 0.05 and w1["cop_m"] > 5e-3, w1  # one point per patch
