"""Patch quadrature: exact on planes, convergent on a stone (analytic spherical cap)."""

import numpy as np
import pytest

from cosim.patch_quadrature import integrate, midpoint_rule, sample_grid, subdivisions_for
from cosim.terrain import FlatHeightField, GridHeightField, HeightField
from cosim.zyx_angles import rotation_zyx
from sole_fem.ground import GravelGround


class Sphere(HeightField):
    """The upper half of a sphere of radius rho [m] centred at (0, 0, zc) over the
    plane z = zc (a stone), exact height and normal."""

    def __init__(self, rho, zc):
        self.rho, self.zc = rho, zc

    def height_normal(self, x, y):
        x, y = np.asarray(x, float), np.asarray(y, float)
        r2 = x * x + y * y
        u = np.sqrt(np.maximum(self.rho**2 - r2, 0.0))
        inside = r2 < self.rho**2
        n = np.zeros((3,) + x.shape)
        n[0] = np.where(inside, x / self.rho, 0.0)
        n[1] = np.where(inside, y / self.rho, 0.0)
        n[2] = np.where(inside, u / self.rho, 1.0)
        return self.zc + u, n


def _cap_integral(rho, b):
    """∫ max(0, h - z) n_z dA of the sphere above the plane z = zc + b (0 <= b < rho):
    with u = sqrt(ρ² - r²), n_z = u/ρ and r dr = -u du: (2π/ρ) ∫_b^ρ (u - b) u² du
    = (2π/ρ)(ρ⁴/4 - bρ³/3 + b⁴/12)  [m³]."""
    return 2 * np.pi / rho * (rho**4 / 4 - b * rho**3 / 3 + b**4 / 12)


def test_rule_geometry():
    r = midpoint_rule((0.02, 0.01), (4, 2))
    assert r.n_points == 8 and r.weights.sum() == pytest.approx(1.0)
    assert np.all(np.abs(r.offsets[:, 0]) < 0.01) and np.all(np.abs(r.offsets[:, 1]) < 0.005)
    np.testing.assert_allclose(r.offsets.mean(axis=0), 0.0, atol=1e-18)
    sx, sy = r.second_moments()
    assert sx == pytest.approx(0.02**2 * (1 - 1 / 16) / 12, rel=1e-12)
    assert sy == pytest.approx(0.01**2 * (1 - 1 / 4) / 12, rel=1e-12)
    assert r.spacing == pytest.approx((0.005, 0.005))
    assert midpoint_rule((0.02, 0.01)).second_moments() == (0.0, 0.0)
    assert subdivisions_for((0.0187, 0.0186), 0.005) == (4, 4)
    assert subdivisions_for((0.02, 0.01), 0.005) == (4, 2)
    for bad in ((0, 1), (1, -1), "ab", (1, 2, 3)):
        with pytest.raises(ValueError, match="size"):
            midpoint_rule(bad, (2, 2))
    for bad in ((0, 1), (1.5, 2), (True, 2), 3):
        with pytest.raises(ValueError, match="n_sub"):
            midpoint_rule((0.02, 0.02), bad)
    with pytest.raises(ValueError, match="spacing"):
        subdivisions_for((0.02, 0.02), 0)
    with pytest.raises(ValueError, match="PatchRule"):
        integrate("flat", np.zeros((1, 3)), np.eye(3), (2, 2))


@pytest.mark.parametrize("n", [1, 2, 5])
def test_planes_are_integrated_exactly(n):
    """A tilted patch on flat ground, fully penetrated: the penetration is linear over
    the patch, so every midpoint rule gives the centre's depth and the centroid of the
    linear pressure."""
    a, b = 0.0187, 0.0186
    rule = midpoint_rule((a, b), (n, n))
    R = rotation_zyx(0.3, 0.02, -0.015)
    c = np.array([[0.01, -0.02, -1e-3], [0.0, 0.0, -5e-4]])
    res = integrate(FlatHeightField(0.0), c, R, rule)
    np.testing.assert_allclose(res.depth, -c[:, 2], rtol=1e-12)
    np.testing.assert_allclose(res.contact_fraction, 1.0)
    np.testing.assert_allclose(res.force_dir, np.column_stack([0 * c[:, :2], -c[:, 2]]), atol=1e-18)
    # centroid of a linear pressure d(o) = d0 + g·o over the sub-points: c + R Σ w d o / d0
    P = rule.points(c, R)
    d = -P[..., 2]
    ref = (d[..., None] * P).sum(axis=1) / d.sum(axis=1)[:, None]
    np.testing.assert_allclose(res.centre_of_pressure, ref, atol=1e-15)
    # out of contact: no depth, the centre of pressure at the patch centre
    res = integrate(FlatHeightField(-0.01), c, R, rule)
    assert np.all(res.depth == 0) and np.all(res.contact_fraction == 0)
    np.testing.assert_allclose(res.centre_of_pressure, c)


def test_one_sub_point_is_the_point_contact():
    g = GravelGround(seed=4, extent=(-0.1, 0.1, -0.1, 0.1))
    hf = GridHeightField(g)
    c = np.column_stack([np.linspace(-0.05, 0.05, 9), np.linspace(0.04, -0.03, 9), np.full(9, g.z - 0.002)])
    res = integrate(hf, c, np.eye(3), midpoint_rule((0.02, 0.02)))
    h, n = hf.height_normal(c[:, 0], c[:, 1])
    np.testing.assert_allclose(res.depth, np.maximum((h - c[:, 2]) * n[2], 0), rtol=1e-14)
    # the compiled lookup agrees with GridHeightField
    for x, y in c[:, :2]:
        hh, n0, n1, n2 = sample_grid(hf.z, hf.x0, hf.y0, hf.dx, x, y)
        h1, nn = hf.height_normal(np.array(x), np.array(y))
        np.testing.assert_allclose([hh, n0, n1, n2], [h1, *nn], rtol=1e-13, atol=1e-16)


def test_a_stone_between_sample_points_converges_to_the_spherical_cap():
    """A 6 mm-radius stone sticking 1.5 mm into an 18.7 mm patch, off the patch
    centre (where a point contact sees nothing): the integral converges to the
    analytic cap, faster than first order."""
    rho, depth = 0.006, 0.0015
    a = 0.0187
    stone = Sphere(rho, zc=-rho)
    plane_z = -depth  # the patch plane: the cap above it has height 1.5 mm
    c = np.array([[0.004, -0.003, plane_z]])
    exact = _cap_integral(rho, rho - depth) / (a * a)
    assert integrate(stone, c, np.eye(3), midpoint_rule((a, a))).depth[0] == 0.0
    errs = []
    for n in (4, 8, 16, 32):
        got = integrate(stone, c, np.eye(3), midpoint_rule((a, a), (n, n))).depth[0]
        errs.append(abs(got / exact - 1))
    assert errs[-1] < 0.01
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.mean(rates) > 1.2, (errs, rates)
    # the force acts at the stone's axis
    r = integrate(stone, c, np.eye(3), midpoint_rule((a, a), (32, 32)))
    np.testing.assert_allclose(r.centre_of_pressure[0, :2], 0.0, atol=2e-4)
