import numpy as np
import pytest
import trimesh

from sole_fem.ground import FlatGround, GravelGround, PlankToGravel


def _brute_height(g, x, y):
    h = np.full(x.shape, g.bed_z)
    for c, (a, b, cc), yaw in zip(g.centers, g.semi_axes, g.yaw):
        dx, dy = x - c[0], y - c[1]
        u = np.cos(yaw) * dx + np.sin(yaw) * dy
        v = -np.sin(yaw) * dx + np.cos(yaw) * dy
        q = 1 - (u / a) ** 2 - (v / b) ** 2
        h = np.where(q > 0, np.maximum(h, c[2] + cc * np.sqrt(np.clip(q, 0, None))), h)
    return h


def test_flat_ground():
    g = FlatGround(z=0.03)
    x = np.linspace(-1, 1, 7)
    assert np.all(g.height(x, 0.2 * x) == 0.03)
    assert np.allclose(g.normal(x, x), [0, 0, 1])
    m = g.to_trimesh(resolution=0.5)
    assert isinstance(m, trimesh.Trimesh)
    assert np.allclose(m.vertices[:, 2], 0.03)
    assert np.isclose(m.area, 4.0)


def test_gravel_seeded_reproducible_and_stone_sizes():
    g1 = GravelGround(seed=7, extent=(-0.15, 0.15, -0.1, 0.1))
    g2 = GravelGround(seed=7, extent=(-0.15, 0.15, -0.1, 0.1))
    g3 = GravelGround(seed=8, extent=(-0.15, 0.15, -0.1, 0.1))
    assert np.array_equal(g1.centers, g2.centers)
    assert not np.array_equal(g1.centers[:5], g3.centers[:5])
    d = g1.diameters
    assert d.min() >= 0.010 and d.max() <= 0.020
    assert d.max() - d.min() > 0.008  # the grading is really spread over 10-20 mm
    assert 0.6 <= g1.coverage() < 0.62
    # the highest stone top is exactly z, all heights in [bed, z]
    x = np.random.default_rng(0).uniform(-0.15, 0.15, 3000)
    y = np.random.default_rng(1).uniform(-0.1, 0.1, 3000)
    h = g1.height(x, y)
    assert h.max() <= g1.z + 1e-12 and h.min() >= g1.bed_z
    top = g1.centers[:, 2] + g1.semi_axes[:, 2]
    assert np.isclose(top.max(), g1.z)
    assert np.all(top >= g1.z - g1.relief - 1e-12)
    # vectorised lookup equals the brute-force upper envelope
    assert np.allclose(h, _brute_height(g1, x, y), atol=1e-15)
    # a real relief: many points on stones, some on the bed
    assert np.mean(h > g1.bed_z) > 0.4 and np.mean(h == g1.bed_z) > 0.05


def test_gravel_normal_and_trimesh():
    g = GravelGround(seed=3, extent=(-0.05, 0.05, -0.05, 0.05))
    k = 0
    c, cc = g.centers[k], g.semi_axes[k][2]
    # at the top of a stone that is not covered, the normal is vertical
    p = c[:2]
    if np.isclose(g.height(p[0], p[1]), c[2] + cc):
        assert np.allclose(g.normal(p[0], p[1]), [0, 0, 1], atol=1e-6)
    m = g.to_trimesh(resolution=0.002)
    assert np.allclose(m.vertices[:, 2], g.height(m.vertices[:, 0], m.vertices[:, 1]))
    n = np.asarray(m.face_normals)
    assert np.all(n[:, 2] > 0)


def test_plank_to_gravel():
    p = PlankToGravel.make(plank_length=0.3, plank_top=0.002, x_start=-0.5, gravel_length=0.4, seed=1)
    x = np.linspace(-0.49, 0.19, 300)
    h = p.height(x, np.zeros_like(x))
    assert np.all(h[x < -0.2] == 0.002)
    on_gravel = h[x > -0.2]
    assert on_gravel.max() <= 0.002 + 1e-12 and on_gravel.std() > 0.0005


@pytest.mark.parametrize(
    "kw",
    [
        dict(extent=(0, -1, 0, 1)),
        dict(d_min=0.02, d_max=0.01),
        dict(packing=0.95),
        dict(seed=1.5),
        dict(seed=-1),
        dict(relief=-0.001),
        dict(extent=(0, 1, 0)),
    ],
)
def test_gravel_bad_input(kw):
    with pytest.raises(ValueError):
        GravelGround(**kw)


def test_a_negative_seed_says_what_is_allowed():
    with pytest.raises(ValueError, match=r"seed must be an integer >= 0, got -1"):
        GravelGround(seed=-1)
