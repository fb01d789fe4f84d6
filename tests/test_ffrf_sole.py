"""Tests of cosim.ffrf_sole: the FEM sole as an Exudyn FFRF reduced-order body.

Reference solutions: sole_fem.linear (bonded K6) and sole_fem.contact (neo-Hookean
sole on flat ground, sticking unilateral contact) under the standing load
F_z = 39 kg · g / 2 (+ the foam's own weight).
"""
import math

import meshio
import numpy as np
import pytest

from cosim.ffrf_sole import (
    FFRFSoleConfig,
    PatchContact,
    SoleRig,
    build_modes,
    ep_rotation,
    reduced_plate_stiffness,
)
from sole_fem.ground import FlatGround

FZ_BLOCK = 39.0 * 9.81 / 2


@pytest.fixture(scope="module")
def cfg():
    return FFRFSoleConfig()


@pytest.fixture(scope="module")
def modes(cfg):
    return build_modes(cfg)


@pytest.fixture(scope="module")
def nonlinear():
    """neo-Hookean contact solves on the same mesh: compression and pitch."""
    from sole_fem.contact import SoleContact
    from sole_fem.material import Material
    from sole_fem.mesh import box_mesh

    c = FFRFSoleConfig()
    sc = SoleContact(box_mesh(c.length, c.width, c.thickness, *c.mesh), Material(),
                     model="neo_hookean", ground=FlatGround())
    fz = FZ_BLOCK + 0.02 * 0.224 * 0.13 * 200.0 * 9.81  # block + foam weight
    return {"fz": fz,
            "flat": sc.solve(mu=np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0])).delta,
            "pitch": sc.solve(mu=np.array([0.0, 0.0, fz, 0.02, 0.0, 0.0])).delta}


# ------------------------------------------------------------------ inputs
@pytest.mark.parametrize("kwargs, match", [
    ({"patches": (6, 4)}, "coarser than max_pitch"),
    ({"patches": (0, 4)}, "integers"),
    ({"friction": -0.1}, "friction"),
    ({"nu": 0.5}, "Poisson"),
    ({"mesh": (23, 13)}, "mesh"),
    ({"patches": (30, 7)}, "finer than the bottom nodes"),
])
def test_bad_config_is_a_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FFRFSoleConfig(**kwargs)


def test_bad_rig_inputs(modes, cfg):
    with pytest.raises(ValueError, match="load"):
        SoleRig(cfg, modes=modes, load=[1.0, 2.0])
    with pytest.raises(ValueError, match="block_mass"):
        SoleRig(cfg, modes=modes, block_mass=-1.0)
    with pytest.raises(ValueError, match="ground"):
        PatchContact(modes, cfg, ground="flat")


# ------------------------------------------------------------------- modes
def test_mode_basis_is_ritz_orthogonal_and_clamped_at_the_top(modes):
    Phi = modes.Phi
    Mr = Phi.T @ (modes.M @ Phi)
    Kr = Phi.T @ (modes.K @ Phi)
    assert np.allclose(Mr, np.eye(modes.n_modes), atol=1e-8)
    assert np.allclose(Kr, np.diag(modes.omega2), atol=1e-6 * modes.omega2.max())
    top_dofs = (3 * modes.top[:, None] + np.arange(3)).ravel()
    assert np.abs(Phi[top_dofs]).max() == 0.0  # top bonded to the frame (the foot)
    assert modes.n_modes == 3 + 12 * 7 + 6
    assert np.all(modes.omega2 > 0)
    # patch areas tile the sole
    assert math.isclose(modes.patch_area.sum(), 0.224 * 0.13, rel_tol=1e-12)


def test_reduced_stiffness_matches_full_fem(modes, cfg):
    """Static compression / roll / pitch of the reduced sole (patches stuck by the
    penalty) within 4 % of the full linear FEM with a bonded bottom."""
    from sole_fem.linear import assemble, condense_plate

    K6 = condense_plate(assemble(modes.mesh, cfg.material, with_mass=False)).K6
    K6r = reduced_plate_stiffness(modes, cfg)
    ratio = np.diag(K6r) / np.diag(K6)
    assert np.all(ratio[[2, 3, 4]] < 1.0)  # penalty contact can only soften
    assert np.all(np.abs(ratio[[2, 3, 4]] - 1) < 0.04), ratio


def test_interface_modes_alone_are_far_too_stiff(cfg):
    """Why the bottom attachment modes are there: with the 12 HCB interface modes
    only (top clamped, bottom free), the standing sole is > 10× too stiff in
    compression and tilt (measured ~70×)."""
    from sole_fem.linear import assemble, condense_plate

    m = build_modes(cfg, n_eig=12, static_modes=False)
    K6 = condense_plate(assemble(m.mesh, cfg.material, with_mass=False)).K6
    ratio = np.diag(reduced_plate_stiffness(m, cfg)) / np.diag(K6)
    assert np.all(ratio[[2, 3, 4]] > 10.0), ratio


# ---------------------------------------------------------------- contact law
def _state(modes, z=0.0199):
    rng = np.random.default_rng(3)
    q = np.zeros(7 + modes.n_modes)
    q[:3] = [0.001, -0.002, z]
    e = np.array([1.0, 0.01, -0.02, 0.005])
    q[3:7] = e / np.linalg.norm(e)
    q[7:] = 1e-6 * rng.standard_normal(modes.n_modes)
    qt = np.zeros_like(q)
    return q, qt


def _tangent(q, dq):
    """Keep δe tangent to the unit sphere of Euler parameters (Exudyn holds |e| = 1)."""
    e = q[3:7]
    dq[3:7] -= (e @ dq[3:7]) * e
    return dq


def test_generalized_force_does_the_virtual_work_of_the_patch_forces(modes, cfg):
    c = PatchContact(modes, cfg, FlatGround())
    q, qt = _state(modes)
    st, R, G, r = c.evaluate(q, qt)
    assert st.active.sum() > 10
    Q = c.generalized_force(q, qt)
    rng = np.random.default_rng(5)
    for _ in range(3):
        dq = _tangent(q, rng.standard_normal(q.size) * 1e-7)
        x1 = c.kinematics(q + dq, qt)[3]
        x0 = c.kinematics(q - dq, qt)[3]
        work = np.sum(st.force * (x1 - x0) / 2)
        assert math.isclose(Q @ dq, work, rel_tol=1e-5, abs_tol=1e-12)


def test_no_force_off_the_ground_and_unilateral(modes, cfg):
    c = PatchContact(modes, cfg, FlatGround())
    q, qt = _state(modes, z=0.03)  # bottom ≥ 3 mm above the ground despite the tilt
    assert np.all(c.generalized_force(q, qt) == 0.0)
    q, qt = _state(modes, z=0.0199)
    qt[2] = 10.0  # leaving fast: damping must not pull
    st = c.evaluate(q, qt)[0]
    assert np.all(st.fn >= 0.0)


def test_linearized_step_force_equals_the_law_and_its_tangent(modes, cfg):
    """In stick, the linearized step force is the nonlinear law at the step start,
    and its K, D predict the law's change to first order."""
    c = PatchContact(modes, cfg, FlatGround())
    q, qt = _state(modes)
    c.update_anchors(q, qt)  # anchors at the current points: every patch sticks
    Q0, K, D = c.linearize(q, qt, 1e-3)
    st = c.evaluate(q, qt)[0]
    assert c.frozen["active"].sum() == st.active.sum() > 10
    assert not c.frozen["slipping"].any()
    np.testing.assert_allclose(Q0, c.generalized_force(q, qt), rtol=1e-12, atol=1e-9)
    rng = np.random.default_rng(11)
    dq = _tangent(q, rng.standard_normal(q.size) * 1e-9)
    dQ = c.generalized_force(q + dq, qt) - c.generalized_force(q - dq, qt)
    assert np.linalg.norm(K @ (2 * dq) + dQ) < 1e-3 * np.linalg.norm(dQ)
    dv = rng.standard_normal(q.size) * 1e-4
    dv[3:7] = 0.0
    dQv = c.generalized_force(q, qt + dv) - c.generalized_force(q, qt - dv)
    assert np.linalg.norm(D @ (2 * dv) + dQv) < 1e-6 * np.linalg.norm(dQv)
    # the frozen law reports the same patch forces at the step start
    fr = c.evaluate_frozen(q, qt)
    np.testing.assert_allclose(fr.force, st.force, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(c.frozen["start"].force, fr.force, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(c.frozen["start"].fn, fr.fn, rtol=1e-12, atol=1e-12)


def test_linearized_step_predicts_landing_and_slides_at_the_cap(modes, cfg):
    c = PatchContact(modes, cfg, FlatGround())
    # 5 µm above the ground, falling at 10 mm/s: lands within a 1 ms step
    q, qt = _state(modes, z=0.02 + 5e-6)
    q[3:7], q[7:] = [1.0, 0.0, 0.0, 0.0], 0.0
    qt[2] = -0.01
    c.update_anchors(q, qt)
    c.linearize(q, qt, 1e-3)
    assert c.frozen["active"].all()
    c.anchor = None
    c.linearize(q, qt, 1e-4)  # a shorter step: not in reach
    assert not c.frozen["active"].any()
    # pressed 3 µm in and dragged sideways 1 mm from the anchors: every patch slides
    # with the Coulomb force μ F_n against the drag
    q, qt = _state(modes, z=0.02 - 3e-6)
    q[3:7], q[7:] = [1.0, 0.0, 0.0, 0.0], 0.0
    c.anchor = None
    c.update_anchors(q, qt)
    c.anchor[:, 0] -= 1e-3
    Q0, K, D = c.linearize(q, qt, 1e-3)
    st = c.evaluate_frozen(q, qt)
    assert st.slipping.all()
    np.testing.assert_allclose(-st.force[:, 0], cfg.friction * st.fn, rtol=1e-9)
    assert Q0[2] == pytest.approx(st.fn.sum(), rel=1e-12)


def test_pvd_collection_lists_the_files(tmp_path):
    import xml.etree.ElementTree as ET

    from cosim.ffrf_sole import write_pvd

    p = write_pvd(tmp_path / "s.pvd", [(0.0, "a_000000.vtu", 0), (0.005, "b & c.vtu", 1)])
    sets = ET.parse(p).getroot().find("Collection").findall("DataSet")
    assert [(float(d.get("timestep")), d.get("file"), d.get("part")) for d in sets] == [
        (0.0, "a_000000.vtu", "0"), (0.005, "b & c.vtu", "1")]


# --------------------------------------------------------------------- rig
@pytest.fixture(scope="module")
def standing(modes, cfg):
    return SoleRig(cfg, modes=modes).run(t_end=0.3)


def test_rig_carries_the_load(standing):
    f = standing.final(0.05)
    assert abs(f["force"][2] - standing.expected_fz) < 0.02 * standing.expected_fz
    assert np.all(np.abs(f["force"][:2]) < 0.01 * standing.expected_fz)
    assert np.all(np.abs(f["cop"]) < 1e-4)


def test_rig_compression_matches_nonlinear_fem(standing, nonlinear):
    dz = standing.final(0.05)["frame"][2]
    assert dz < 0
    assert abs(dz / nonlinear["flat"][2] - 1) < 0.10, (dz, nonlinear["flat"][2])


def test_rig_penetration_bound(standing, modes):
    """Patch points (where the contact acts) stay within 10 µm of the ground; every
    bottom node within 0.1 mm (a third of the 0.31 mm compression)."""
    assert standing.max_penetration.max() < 1e-4
    dz = -standing.final(0.05)["frame"][2]
    k_patch = 100.0 * 0.32e6 / 0.02 * modes.patch_area.min()
    assert standing.expected_fz / modes.n_patches / k_patch < 1e-5
    assert standing.max_penetration.max() < dz / 3


def test_rig_pitch_tilt_matches_nonlinear_fem(modes, cfg, nonlinear):
    fz = nonlinear["fz"]
    res = SoleRig(cfg, modes=modes, load=[0, 0, 0, 0, 0.02 * fz, 0], ramp=0.1).run(t_end=0.35)
    f = res.final(0.05)
    assert abs(f["cop"][0] - 0.02) < 1e-3
    theta_y = f["frame"][4]
    assert theta_y > 0  # toe down when the CoP moves forward
    assert abs(theta_y / nonlinear["pitch"][4] - 1) < 0.10, (theta_y, nonlinear["pitch"][4])


def test_rig_holds_a_small_shear_without_drift(tmp_path):
    """Shear of 10 % of the weight (μ = 0.8) for 5 s: the foot moves by the foam's
    elastic shear only, and drifts by < 1 mm (in fact ~µm) after settling. A coarser
    patch grid (6 × 4, 27 + 6 modes) keeps the 5 s run short."""
    c = FFRFSoleConfig(patches=(6, 4), max_pitch=0.04)
    m = build_modes(c)
    shear = 0.1 * FZ_BLOCK
    res = SoleRig(c, modes=m, load=[shear, 0, 0, 0, 0, 0], ramp=0.2,
                  vtk_dir=tmp_path, vtk_every=2000).run(t_end=5.0, h=2e-3, sample_every=25)
    x = res.frame[:, 0]
    after = res.t >= 0.5
    assert np.ptp(x[after]) < 1e-3
    assert np.ptp(x[after]) < 1e-5  # stick: no creep at all
    # elastic shear of the foam: F / K_xx (K_xx ≈ 1.7e5 N/m) to 20 %
    assert 0.8 * shear / 1.75e5 < x[-1] < 1.2 * shear / 1.6e5
    assert np.all(res.n_slipping[after] == 0)
    # deformation output every 2000 steps: 0, 2000 (and the shape is the deformed one)
    files = sorted(tmp_path.glob("sole_*.vtu"))
    assert [f.name for f in files] == ["sole_000000.vtu", "sole_002000.vtu"]
    mesh = meshio.read(files[-1])
    assert mesh.points.shape == (m.mesh.p.shape[1], 3)
    u = mesh.point_data["displacement_sole_frame"]
    bottom = m.bottom
    # the bottom is held by the ground while the foot is pushed forward: it shears back
    assert np.mean(u[bottom, 0]) < -0.5 * shear / 1.75e5


def test_ep_rotation_is_a_rotation():
    e = np.array([0.9, 0.1, -0.3, 0.2])
    e /= np.linalg.norm(e)
    R = ep_rotation(e)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(R), 1.0, rel_tol=1e-12)


def test_mode_convergence_study_converges_and_is_written(tmp_path):
    from cosim.ffrf_sole import mode_convergence, write_convergence

    rows = mode_convergence(FFRFSoleConfig(max_pitch=1.0), grids=((2, 2), (4, 3), (6, 4)), n_eigs=(0,))
    pitch = [r["tilt_y_ratio"] for r in rows]
    roll = [r["tilt_x_ratio"] for r in rows]
    assert pitch[0] > pitch[1] > pitch[2] > 1.0 and roll[0] > roll[1] > roll[2] > 1.0
    assert abs(pitch[2] - 1) < 0.06 and abs(roll[2] - 1) < 0.10
    assert all(abs(r["compression_ratio"] - 1) < 0.03 for r in rows)
    csv_path, png_path = write_convergence(rows, tmp_path)
    lines = open(csv_path).read().splitlines()
    assert len(lines) == 1 + len(rows) and lines[1].startswith("2x2,0,7,")
    assert open(png_path, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
