"""walking_control.support_kernels: the support-area geometry, compiled and plain Python
alike (a foot's corners, the closest point, the DSP geometry and hull, the projection)."""

import math

import numpy as np
import pytest

from walking_control import support_kernels as sk

A, B = 0.112, 0.065  # half-sizes of the 0.224 x 0.13 m foot


@pytest.mark.parametrize(
    "rect_verts, closest_xy, rect_chord",
    [(sk.rect_verts, sk.closest_xy, sk.rect_chord), (sk._rect_verts, sk._closest_xy, sk._rect_chord)],
)
def test_foot_corners_closest_point_and_chord(rect_verts, closest_xy, rect_chord):
    v = np.empty((4, 2))
    rect_verts(1.0, 2.0, math.pi / 2, A, B, v)  # yawed 90°: x-extent b, y-extent a
    np.testing.assert_allclose(v, [[1 + B, 2 - A], [1 + B, 2 + A], [1 - B, 2 + A], [1 - B, 2 - A]], atol=1e-15)
    assert closest_xy(1.0, 2.05, v) == (1.0, 2.05, True)
    qx, qy, inside = closest_xy(1.5, 2.0, v)
    assert not inside and qx == pytest.approx(1 + B) and qy == pytest.approx(2.0)
    assert rect_chord(0.0, 0.0, 1.0, A, B) == pytest.approx(B)
    assert rect_chord(0.0, 1.0, 0.0, A, B) == pytest.approx(A)


def test_dsp_geometry_hull_and_projection():
    pR, pL = np.array([0.0, -0.1, 0.0]), np.array([0.0, 0.1, 0.0])
    g = np.empty(len(sk.GEO))
    assert sk.dsp_geometry(pR, pL, A, B, g) == pytest.approx(0.2)
    geo = dict(zip(sk.GEO, g.tolist()))
    assert (geo["ux"], geo["uy"], geo["nx"], geo["ny"]) == (0.0, 1.0, -1.0, 0.0)
    assert geo["hR"] == pytest.approx(A) and geo["hL"] == pytest.approx(A)
    assert sk.t_h(g, 0.03, 0.0) == pytest.approx((0.5, -0.03))
    hull = np.empty((4, 2))
    sk.dsp_hull(g, hull)
    np.testing.assert_allclose(hull, [[-A, -0.1], [A, -0.1], [A, 0.1], [-A, 0.1]], atol=1e-15)
    # inside the hull: unchanged, both feet; beyond (R): onto the right foot
    assert sk.project(0.05, 0.0, False, True, pR, pL, A, B, 0.05, g) == (0.05, 0.0, 0)
    qx, qy, support = sk.project(0.0, -0.3, False, True, pR, pL, A, B, 0.05, g)
    assert support == 1 and (qx, qy) == pytest.approx((0.0, -0.1 - B))
    # SSP on the left foot; feet closer than min_dist in DSP: -1
    qx, qy, support = sk.project(0.3, 0.1, True, False, pR, pL, A, B, 0.05, g)
    assert support == 2 and (qx, qy) == pytest.approx((A, 0.1))
    assert sk.project(0.0, 0.0, False, True, pR, pR, A, B, 0.05, g)[2] == -1
