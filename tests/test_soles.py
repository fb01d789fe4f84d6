"""cosim.soles: the bed matches the FEM's K6, the rigid sole, the registry (the contact law and
its tangents: tests/test_point_contact.py)."""

import numpy as np
import pytest

from cosim.soles import SOLE_BUILDERS, bed_sole, build_sole, rigid_sole


def test_bed_stiffness_matches_K6_within_5_percent(bed, sole_model):
    """Every entry of the bed's 6×6 at the sole-frame origin against the FEM K6,
    relative to sqrt(K_ii K_jj) (couplings included); diagonals relative."""
    K = bed.stiffness6()
    K6 = sole_model.K6
    d = np.diag(K6)
    scale = np.sqrt(np.outer(d, d))
    assert np.max(np.abs(K - K6) / scale) < 0.05
    np.testing.assert_array_less(np.abs(np.diag(K) / d - 1.0), 0.05)
    # the x/pitch and y/roll couplings are what the shear-centre lever reproduces
    assert K[0, 4] == pytest.approx(K6[0, 4], rel=0.05)
    assert K[1, 3] == pytest.approx(K6[1, 3], rel=0.05)
    np.testing.assert_allclose(K, K.T, atol=1e-9 * np.abs(K).max())


def test_bed_geometry_pitch_and_damping(bed, sole_model):
    dx, dy = bed.meta["pitch"]
    assert dx <= 0.020 and dy <= 0.020  # no coarser than the gravel stones
    assert bed.n_points == 84
    np.testing.assert_allclose(bed.p_normal[:, 2], -sole_model.thickness)
    assert -sole_model.thickness < bed.meta["z_t"] < 0
    # contact points stay inside the footprint
    assert np.all(np.abs(bed.p_normal[:, 0]) < sole_model.length / 2)
    assert np.all(np.abs(bed.p_normal[:, 1]) < sole_model.width / 2)
    # stiffness-proportional damping, positive
    tau = bed.d_n / bed.k_n
    np.testing.assert_allclose(tau, tau[0])
    assert 0 < tau[0] < 0.01


def test_rigid_sole_is_stiff_and_reaches_the_edges():
    s = rigid_sole()
    K = s.stiffness6()
    assert K[2, 2] == pytest.approx(1e7)
    assert s.thickness == 0.0
    assert np.abs(s.p_normal[:, 0]).max() == pytest.approx(0.112)
    assert np.abs(s.p_normal[:, 1]).max() == pytest.approx(0.065)
    assert max(s.meta["pitch"]) <= 0.020


def test_registry_and_errors(sole_model):
    assert set(SOLE_BUILDERS) >= {"bed", "rigid"}
    assert build_sole("rigid").kind == "rigid"
    assert build_sole("bed", sole_model=sole_model).kind == "bed"
    with pytest.raises(ValueError, match="unknown; allowed: bed, rigid"):
        build_sole("ffrf-not-yet")
    with pytest.raises(ValueError, match="SoleModel"):
        bed_sole(sole_model="default")
