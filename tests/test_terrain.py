"""The contact model's terrain: exact plane, and gridded sole_fem.ground surfaces."""

import numpy as np
import pytest

from cosim.terrain import FlatHeightField, GridHeightField, as_height_field
from sole_fem.ground import FlatGround, GravelGround, PlankToGravel


def test_flat_is_exact():
    hf = as_height_field("flat")
    assert isinstance(hf, FlatHeightField) and hf.flat
    x = np.linspace(-1, 1, 7).reshape(7, 1) * np.ones((1, 3))
    h, n = hf.height_normal(x, x.T[:3].T)
    np.testing.assert_array_equal(h, 0.0)
    assert n.shape == (3, 7, 3)
    np.testing.assert_array_equal(n[2], 1.0)
    hf2 = as_height_field(FlatGround(z=0.05))
    assert hf2.flat and hf2.height(0.3, -0.2) == pytest.approx(0.05)


@pytest.fixture(scope="module")
def gravel():
    return GravelGround(seed=4, extent=(-0.2, 0.2, -0.15, 0.15))


def test_gravel_grid_follows_the_ground(gravel):
    hf = as_height_field(gravel)
    assert isinstance(hf, GridHeightField) and not hf.flat
    rng = np.random.default_rng(0)
    x = rng.uniform(-0.18, 0.18, 5000)
    y = rng.uniform(-0.13, 0.13, 5000)
    h, n = hf.height_normal(x, y)
    err = h - gravel.height(x, y)
    # 1 mm grid on 10-20 mm stones: sub-millimetre except at steep stone edges
    assert np.sqrt(np.mean(err**2)) < 5e-4
    assert np.percentile(np.abs(err), 95) < 1e-3
    np.testing.assert_allclose(np.linalg.norm(n, axis=0), 1.0, atol=1e-12)
    assert np.all(n[2] > 0)
    # exact at the grid nodes
    xs = hf.x0 + hf.dx * np.array([50, 120, 233])
    ys = hf.y0 + hf.dx * np.array([40, 71, 199])
    np.testing.assert_allclose(hf.height(xs, ys), gravel.height(xs, ys), atol=1e-12)
    # stones are felt: relief of several mm under a foot-sized patch
    X, Y = np.meshgrid(np.linspace(-0.11, 0.11, 40), np.linspace(-0.06, 0.06, 25))
    hh = hf.height(X, Y)
    assert 0.002 < hh.max() - hh.min() < 0.02


def test_normals_are_the_interpolated_slope(gravel):
    hf = as_height_field(gravel)
    rng = np.random.default_rng(2)
    x = rng.uniform(-0.15, 0.15, 200)
    y = rng.uniform(-0.1, 0.1, 200)
    e = 1e-7
    hx = (hf.height(x + e, y) - hf.height(x - e, y)) / (2 * e)
    hy = (hf.height(x, y + e) - hf.height(x, y - e)) / (2 * e)
    _, n = hf.height_normal(x, y)
    np.testing.assert_allclose(-n[0] / n[2], hx, atol=1e-5)
    np.testing.assert_allclose(-n[1] / n[2], hy, atol=1e-5)


def test_plank_to_gravel_and_outside_the_grid():
    g = PlankToGravel.make(plank_length=0.3, x_start=-0.3, gravel_length=0.3, width=0.3, seed=1)
    hf = as_height_field(g)
    assert hf.height(-0.2, 0.0) == pytest.approx(g.plank_top)
    assert hf.height(-5.0, 0.0) == pytest.approx(g.plank_top)  # edge value beyond the grid
    x = np.linspace(0.05, 0.25, 50)
    assert np.ptp(hf.height(x, np.zeros_like(x))) > 1e-3  # gravel after the plank


def test_bad_terrain_is_a_clear_error():
    with pytest.raises(ValueError, match="allowed: 'flat'"):
        as_height_field("moon")
    with pytest.raises(ValueError, match="terrain must be"):
        as_height_field(42)
    with pytest.raises(ValueError, match="resolution"):
        GridHeightField(GravelGround(seed=0, extent=(-0.05, 0.05, -0.05, 0.05)), resolution=0.0)
