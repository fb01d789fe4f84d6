"""walking_control.distribution_kernels: one distribution tick — the split's forces add
up to the LIPM net force, μ in the sole frames, the flags."""

import math

import numpy as np
import pytest

from walking_control.distribution_kernels import ROW, SLOTS, _mu_in_sole, distribute, mu_in_sole
from walking_control.support_kernels import GEO

A, B = 0.112, 0.065
M, G, OM2 = 39.0, 9.81, 9.81 / 0.78


def _run(zmp, com, ssp, stance, pR, pL, min_dist=0.05):
    out = np.empty(ROW)
    arrays = (np.array(zmp, dtype=float), np.array(com, dtype=float), np.array(pR), np.array(pL))
    consts = (A, B, min_dist, M, OM2, G, np.empty(len(GEO)), out)
    code = distribute(arrays[0], arrays[1], ssp, stance, arrays[2], arrays[3], *consts)
    return code, {k: out[a:b] for k, (a, b) in SLOTS.items()}


def test_dsp_split_adds_up_to_the_net_force():
    code, r = _run((0.02, 0.03), (0.0, 0.0), False, 0, (0.0, -0.1, 0.0), (0.0, 0.1, 0.0))
    assert code == 0 and r["projected"][0] == 0.0 and r["degenerate"][0] == 0.0
    assert r["fz"].sum() == pytest.approx(M * G)
    assert r["fz"][1] / (M * G) == pytest.approx(0.65)  # t = (0.03 + 0.1) / 0.2
    np.testing.assert_allclose(r["force_R"][:2] + r["force_L"][:2], M * OM2 * -np.array([0.02, 0.03]))
    # moments balance about the ZMP: the weighted CoPs give the ZMP back
    cop = (r["fz"][0] * r["cop_R"] + r["fz"][1] * r["cop_L"]) / r["fz"].sum()
    np.testing.assert_allclose(cop, [0.02, 0.03], atol=1e-12)


def test_ssp_projection_degenerate_feet_and_unknown_stance():
    code, r = _run((0.5, -0.1), (0.0, -0.1), True, 0, (0.0, -0.1, 0.0), (0.0, 0.1, 0.0))
    assert code == 1 and r["projected"][0] == 1.0 and r["zmp"].tolist() == pytest.approx([A, -0.1])
    assert r["fz"].tolist() == [M * G, 0.0] and r["cop_L"].tolist() == [0.0, 0.1]
    code, r = _run((0.0, 0.0), (0.0, 0.0), False, 1, (0.0, -0.01, 0.0), (0.0, 0.01, 0.0))
    assert code == 2 and r["degenerate"][0] == 1.0
    assert _run((0.0, 0.0), (0.0, 0.0), True, -1, (0.0, -0.1, 0.0), (0.0, 0.1, 0.0))[0] == -2
    assert _run((0.0, np.nan), (0.0, 0.0), True, 0, (0.0, -0.1, 0.0), (0.0, 0.1, 0.0))[0] == -3
    assert _run((0.0, 0.0), (0.0, 0.0), True, 0, (0.0, -0.1, 0.0), (0.0, 0.1, np.inf))[0] == -3


@pytest.mark.parametrize("fn", [mu_in_sole, _mu_in_sole])
def test_mu_in_sole_rotates_into_the_sole_frame(fn):
    out = np.empty(6)
    fn(10.0, 0.0, 300.0, 1.0, 2.01, np.array([1.0, 2.0, math.pi / 2]), out)
    np.testing.assert_allclose(out, [0.0, -10.0, 300.0, 0.01, 0.0, 0.0], atol=1e-15)


@pytest.mark.parametrize("fn", ["top_face", "_top_face"])  # compiled and plain Python
def test_top_face_moves_each_cop_up_by_h_along_the_force(fn):
    """x_top = x_g + h F_x/F_z, y_top = y_g + h F_y/F_z; the forces and Γ_z are kept, and
    an unloaded foot keeps its CoP."""
    import walking_control.distribution_kernels as dk

    mu_R = np.array([12.0, -8.0, 240.0, 0.011, -0.004, 0.3])
    mu_L = np.array([3.0, 1.0, 0.0, 0.02, 0.01, -0.1])  # F_z = 0: no move
    out = np.empty((2, 6))
    getattr(dk, fn)(mu_R, mu_L, 0.02, out)
    want = mu_R.copy()
    want[3] += 0.02 * 12.0 / 240.0
    want[4] += 0.02 * -8.0 / 240.0
    assert out[0].tolist() == want.tolist()
    assert out[1].tolist() == mu_L.tolist()
