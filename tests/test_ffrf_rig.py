"""cosim.ffrf_sole.rig: one FFRF sole under a rigid block on flat ground.

Reference solutions: sole_fem.linear (bonded K6) and sole_fem.contact (neo-Hookean
sole on flat ground, sticking unilateral contact) under the standing load
F_z = 39 kg · g / 2 (+ the foam's own weight).
"""

import meshio
import numpy as np
import pytest

from cosim.ffrf_sole import FFRFSoleConfig, PatchContact, SoleRig, build_modes
from sole_fem.ground import FlatGround

FZ_BLOCK = 39.0 * 9.81 / 2


@pytest.fixture(scope="module")
def cfg(ffrf_cfg):
    return ffrf_cfg


@pytest.fixture(scope="module")
def modes(ffrf_modes):
    return ffrf_modes


@pytest.fixture(scope="module")
def nonlinear():
    """neo-Hookean contact solves on the same mesh: compression and pitch."""
    from sole_fem.contact import SoleContact
    from sole_fem.material import Material
    from sole_fem.mesh import box_mesh

    c = FFRFSoleConfig()
    sc = SoleContact(
        box_mesh(c.length, c.width, c.thickness, *c.mesh), Material(), model="neo_hookean", ground=FlatGround()
    )
    fz = FZ_BLOCK + 0.02 * 0.224 * 0.13 * 200.0 * 9.81  # block + foam weight
    return {
        "fz": fz,
        "flat": sc.solve(mu=np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0])).delta,
        "pitch": sc.solve(mu=np.array([0.0, 0.0, fz, 0.02, 0.0, 0.0])).delta,
    }


def test_bad_rig_inputs(modes, cfg):
    with pytest.raises(ValueError, match="load"):
        SoleRig(cfg, modes=modes, load=[1.0, 2.0])
    with pytest.raises(ValueError, match="block_mass"):
        SoleRig(cfg, modes=modes, block_mass=-1.0)
    with pytest.raises(ValueError, match="ground"):
        PatchContact(modes, cfg, ground="flat")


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
    res = SoleRig(c, modes=m, load=[shear, 0, 0, 0, 0, 0], ramp=0.2, vtk_dir=tmp_path, vtk_every=2000).run(
        t_end=5.0, h=2e-3, sample_every=25
    )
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
