import numpy as np
import pytest
import skfem

from sole_fem.mesh import (
    bottom_nodes,
    box_mesh,
    outline_mesh,
    outline_mesh_2d,
    rounded_rectangle,
    top_nodes,
)


def _poly_area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_box_mesh_bounds_and_faces():
    m = box_mesh(0.224, 0.13, 0.02, 8, 5, 3)
    assert isinstance(m, skfem.MeshHex)
    assert m.t.shape[1] == 8 * 5 * 3
    np.testing.assert_allclose(m.p.min(axis=1), [-0.112, -0.065, -0.02])
    np.testing.assert_allclose(m.p.max(axis=1), [0.112, 0.065, 0.0])
    top, bot = top_nodes(m), bottom_nodes(m)
    assert len(top) == len(bot) == 9 * 6
    assert np.all(m.p[2, top] == 0.0) and np.allclose(m.p[2, bot], -0.02)
    # the top face is centred on the origin (the sole-frame reference point)
    np.testing.assert_allclose(m.p[:2, top].mean(axis=1), [0.0, 0.0], atol=1e-15)


@pytest.mark.parametrize(
    "args",
    [
        (0.0, 0.13, 0.02, 2, 2, 2),
        (0.2, -0.1, 0.02, 2, 2, 2),
        (0.2, 0.1, np.nan, 2, 2, 2),
        (0.2, 0.1, 0.02, 0, 2, 2),
        (0.2, 0.1, 0.02, 2, 2.5, 2),
        (0.2, 0.1, 0.02, 2, 2, True),
    ],
)
def test_box_mesh_rejects_degenerate_geometry(args):
    with pytest.raises(ValueError):
        box_mesh(*args)


def test_rounded_rectangle_is_convex_ccw_and_area_tends_to_analytic():
    L, W, r = 0.224, 0.13, 0.03
    p = rounded_rectangle(L, W, r, n_arc=64)
    area_exact = L * W - (4 - np.pi) * r * r
    assert _poly_area(p) == pytest.approx(area_exact, rel=1e-3)
    with pytest.raises(ValueError, match="corner radius"):
        rounded_rectangle(L, W, 0.1)


def test_outline_mesh_fills_polygon_minus_holes_exactly():
    outer = rounded_rectangle(0.224, 0.13, 0.03)
    hole = rounded_rectangle(0.04, 0.03, 0.01) + np.array([0.03, 0.0])
    m2 = outline_mesh_2d(outer, [hole], h=0.008)
    b = skfem.Basis(m2, skfem.ElementTriP1())
    assert b.dx.sum() == pytest.approx(_poly_area(outer) - _poly_area(hole), rel=1e-10)
    m = outline_mesh(outer, 0.02, holes=[hole], h=0.008, nz=3)
    assert isinstance(m, skfem.MeshWedge1)
    assert m.p.shape[1] == 4 * m2.p.shape[1] and m.t.shape[1] == 3 * m2.t.shape[1]
    assert len(top_nodes(m)) == len(bottom_nodes(m)) == m2.p.shape[1]
    np.testing.assert_allclose([m.p[2].min(), m.p[2].max()], [-0.02, 0.0])


def test_outline_mesh_bad_inputs():
    outer = rounded_rectangle(0.2, 0.1, 0.0)
    with pytest.raises(ValueError, match="not inside"):
        outline_mesh_2d(outer, [outer + 1.0], h=0.01)
    with pytest.raises(ValueError, match="too coarse"):
        outline_mesh_2d(outer, h=0.09)
    with pytest.raises(ValueError, match="n ≥ 3"):
        outline_mesh_2d([[0, 0], [1, 0]], h=0.1)
    with pytest.raises(ValueError, match="thickness"):
        outline_mesh(outer, 0.0)


def _foot_m():
    from test_outline import FOOT_MM, HOLE_MM

    return np.array(FOOT_MM) * 1e-3, np.array(HOLE_MM) * 1e-3


@pytest.mark.parametrize("cells", ["tri", "quad"])
def test_non_convex_outline_with_a_hole_is_meshed_exactly(cells):
    foot, hole = _foot_m()
    m2 = outline_mesh_2d(foot, [hole], h=0.01, cells=cells)
    elem = skfem.ElementTriP1() if cells == "tri" else skfem.ElementQuad1()
    b = skfem.Basis(m2, elem)
    assert np.all(b.dx > 0)  # every element positively oriented
    assert b.dx.sum() == pytest.approx(_poly_area(foot) - _poly_area(hole), rel=1e-12)
    # every outline vertex (the instep's concave corner included) is a mesh node
    for v in np.vstack([foot, hole]):
        assert np.min(np.linalg.norm(m2.p.T - v, axis=1)) < 1e-12
    if cells == "quad":  # all quadrilaterals convex: the cross products of consecutive edges > 0
        q = m2.p.T[m2.t.T]
        e = np.roll(q, -1, axis=1) - q
        cross = e[:, :, 0] * np.roll(e, -1, axis=1)[:, :, 1] - e[:, :, 1] * np.roll(e, -1, axis=1)[:, :, 0]
        assert np.all(cross > 0)


def test_hex_outline_mesh_volume_faces_and_orientation():
    foot, hole = _foot_m()
    m = outline_mesh(foot, 0.02, holes=[hole], h=0.01, nz=3, cells="hex")
    assert isinstance(m, skfem.MeshHex)
    b = skfem.Basis(m, skfem.ElementHex1(), intorder=3)
    assert np.all(b.dx > 0)
    assert b.dx.sum() == pytest.approx((_poly_area(foot) - _poly_area(hole)) * 0.02, rel=1e-12)
    top, bot = top_nodes(m), bottom_nodes(m)
    assert len(top) == len(bot) == m.p.shape[1] // 4


def test_self_intersecting_polygon_is_refused_by_the_mesher():
    with pytest.raises(ValueError, match="crosses itself"):
        outline_mesh_2d([[0, 0], [0.1, 0.05], [0.1, 0], [0, 0.03]], h=0.01)
