"""cosim.ffrf_sole.patch_terrain: the contact integrated over each patch's area,
compiled against its numpy reference and exact on a plane."""

import numpy as np
import pytest

from cosim.ffrf_sole import PatchContact
from sole_fem.ground import FlatGround


@pytest.mark.parametrize("sub", [(1, 1), (4, 4), (8, 8)])
def test_patch_integral_compiled_equals_its_numpy_reference(ffrf_modes, ffrf_cfg, ffrf_state, sub):
    """The compiled sub-point integral (with its terrain-bound skip) against the numpy
    one through cosim.patch_quadrature.integrate, on gravel and flat ground."""
    from dataclasses import replace

    from sole_fem.ground import GravelGround

    modes, cfg = ffrf_modes, ffrf_cfg
    rng = np.random.default_rng(2)
    for ground in (GravelGround(seed=0), FlatGround()):
        c = PatchContact(modes, replace(cfg, subsamples=sub), ground)
        for _ in range(6):
            q, _ = ffrf_state(modes, z=0.0195 + rng.normal(0, 5e-4) - (0.0 if c.flat else 1e-3))
            q[:2] = rng.normal(0, 0.02, 2)
            R, G, r, x, v = c.kinematics(q, np.zeros_like(q))
            a, b = c.patch_law(x, v, R), c.reference_patch_law(x, R)
            assert np.array_equal(a[3], b[3])
            for u, w in zip(a[:3], b[:3]):
                np.testing.assert_allclose(u, w, rtol=1e-10, atol=1e-13)
        assert 0 < a[3].sum() < modes.n_patches


def test_landing_prediction_compiled_equals_its_numpy_reference(ffrf_modes, ffrf_cfg, ffrf_state):
    """A sole coming down fast onto gravel: the patches not touching now get the law
    of their sub-points predicted to touch by the step's end, compiled (the second
    pass over the first pass's sub-point values) as in numpy; and the terrain-bound
    skip changes nothing."""
    from sole_fem.ground import GravelGround

    modes, cfg = ffrf_modes, ffrf_cfg
    c = PatchContact(modes, cfg, GravelGround(seed=0))
    rng = np.random.default_rng(4)
    h = 1e-3
    predicted = 0
    for _ in range(8):
        q, _ = ffrf_state(modes, z=0.0195 + rng.normal(0, 5e-4))
        q[:2] = rng.normal(0, 0.02, 2)
        R, G, r, x, v = c.kinematics(q, np.zeros_like(q))
        v = rng.normal(0, 0.1, v.shape)
        v[:, 2] = -np.abs(rng.normal(0.8, 0.3, len(v)))  # landing at ~0.8 m/s: up to ~1 mm per step
        a, b = c.patch_law(x, v, R, h), c.reference_patch_law(x, R, v, h)
        assert np.array_equal(a[3], b[3])
        for u, w in zip(a[:3], b[:3]):
            np.testing.assert_allclose(u, w, rtol=1e-10, atol=1e-13)
        c_far = c._hmax_grid
        c._hmax_grid = np.full_like(c_far, np.inf)  # no patch skipped
        full = c.patch_law(x, v, R, h)
        c._hmax_grid = c_far
        for u, w in zip(a, full):
            assert np.array_equal(u, w)
        touching_soon = (~a[3]) & ~np.all(np.isclose(a[1], a[2]), axis=1)
        predicted += int(touching_soon.sum())
    assert predicted > 20  # the prediction was exercised


def test_patch_integral_is_exact_on_a_plane(ffrf_modes, ffrf_cfg, ffrf_state):
    """A tilted sole on flat ground, every sub-point of a patch touching: the integral
    is the penetration at the patch point and the law the one-point law's."""
    from dataclasses import replace

    modes, cfg = ffrf_modes, ffrf_cfg

    q, qt = ffrf_state(modes, z=0.0196)
    out = {}
    for sub in ((1, 1), (8, 8)):
        c = PatchContact(modes, replace(cfg, subsamples=sub), FlatGround())
        R, G, r, x, v = c.kinematics(q, qt)
        out[sub] = c.patch_law(x, v, R)
    full = out[(8, 8)][3] & (out[(1, 1)][0] > 1e-3)  # well inside: no sub-point lifts off
    assert full.sum() > 20
    np.testing.assert_allclose(out[(8, 8)][0][full], out[(1, 1)][0][full], rtol=1e-12)
    np.testing.assert_allclose(out[(8, 8)][1][full], np.tile([0.0, 0.0, 1.0], (full.sum(), 1)), atol=1e-15)
    np.testing.assert_allclose(out[(8, 8)][2][full], np.tile([0.0, 0.0, 1.0], (full.sum(), 1)), atol=1e-12)
