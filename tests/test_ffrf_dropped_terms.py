"""cosim.ffrf_sole.dropped_terms: the probe measures exactly the FFRF terms the modal
sole leaves out, checked against their closed forms; along a walk they are small."""

import numpy as np
import pytest

from cosim.ffrf_sole import FFRFSoleConfig, build_modes, ep_glocal, ep_rotation
from cosim.ffrf_sole.dropped_terms import InertiaProbe, measure_walk


@pytest.fixture(scope="module")
def probe():
    cfg = FFRFSoleConfig(patches=(6, 4), max_pitch=0.04)
    return InertiaProbe(build_modes(cfg), cfg)


def _state(probe, seed=0):
    m = probe.m
    rng = np.random.default_rng(seed)
    e = np.array([0.9, 0.1, -0.2, 0.3])
    q = np.r_[0.1, 0.2, 0.3, e / np.linalg.norm(e), 1e-5 * rng.standard_normal(m)]
    return q, np.zeros_like(q), rng


def test_nothing_is_dropped_at_rest(probe):
    q, z, _ = _state(probe)
    rf, rm = probe.residuals(q, z, z)
    assert np.abs(rf).max() > 1.0  # the elastic forces of the deformed modes
    assert np.abs(rf - rm).max() < 1e-12 * np.abs(rf).max()


def test_frame_acceleration_loads_the_modes(probe):
    """The translational coupling: d_η = Ψᵀ Rᵀ p̈ (FFRF's modal load of the frame's
    acceleration), and the reaction on the frame of η̈: d_p = R Ψ η̈."""
    q, z, rng = _state(probe)
    psi = probe.ffrf.modes.translation_participation()
    R = ep_rotation(q[3:7])
    a = z.copy()
    a[:3] = [1.0, -2.0, 10.0]
    d = probe.dropped(q, z, a)
    expected = psi.T @ (R.T @ a[:3])
    np.testing.assert_allclose(d["modal"], expected, rtol=1e-9, atol=1e-10 * np.abs(expected).max())
    a = z.copy()
    a[7:] = 100.0 * rng.standard_normal(probe.m)
    d = probe.dropped(q, z, a)
    expected = R @ psi @ a[7:]
    np.testing.assert_allclose(d["force"], expected, rtol=1e-9, atol=1e-10 * np.abs(expected).max())


def test_spinning_frame_gives_the_centrifugal_modal_load(probe):
    """A frame spinning at ω (body axes), undeformed: the FFRF modal equations carry
    Φᵀ M [ω × (ω × x̄)], which the modal sole drops (sign: residual M q̈ − f)."""
    m = probe.m
    modes = probe.ffrf.modes
    e = np.array([1.0, 0.0, 0.0, 0.0])
    q = np.r_[0.0, 0.0, 0.0, e, np.zeros(m)]
    w = np.array([0.5, -1.0, 3.0])  # rad/s, body axes
    qt = np.zeros_like(q)
    qt[3:7] = 0.25 * ep_glocal(e).T @ w  # G ė = ω
    d = probe.dropped(q, qt, np.zeros_like(q))
    X = modes.nodes
    acc = np.cross(w, np.cross(w, X))  # centripetal acceleration of each node
    expected = modes.Phi.T @ (modes.M @ acc.reshape(-1))
    assert np.abs(expected).max() > 1e-6
    np.testing.assert_allclose(d["modal"], expected, rtol=1e-8, atol=1e-10 * np.abs(expected).max())


def test_dropped_terms_are_small_along_the_first_second_of_a_walk():
    """paper_flat, closed loop, modal sole: the dropped modal forces stay below 1 % of
    the elastic ones on a loaded foot (measured 2.7e-4 rms, 2.2e-3 max over 3.2 s), and
    the dropped force on the frame below 1 N (of ~190 N)."""
    out = measure_walk("paper_flat", max_time=1.0, progress=False)
    for foot, s in out["summary"].items():
        assert s["loaded_ticks"] == 200, foot  # double support: both feet loaded
        assert s["modal_dropped_over_elastic_rms"] < 1e-2, foot
        assert s["modal_dropped_over_elastic_max"] < 2e-2, foot
        assert s["frame_force_dropped_max_N"] < 1.0, foot
