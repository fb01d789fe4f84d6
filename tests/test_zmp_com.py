"""ZMP-COM tracking: the sliding-window integral, the tracker on the lagged LIPM, its checks."""

import numpy as np
import pytest

from walking_control.zmp_com import (
    SlidingIntegral,
    ZmpComConfig,
    ZmpComTracker,
    state_matrices,
)

CFG = ZmpComConfig()
OMEGA = CFG.omega()
TP = CFG.tp
PAPER_POLES = CFG.all_poles()


def test_sliding_integral_forgets_exactly_after_400_ms():
    dt, window = 0.005, 0.4
    n = round(window / dt)  # 80 samples
    integ = SlidingIntegral(window, dim=2)
    t = 0.0
    values = []
    for k in range(3 * n):
        t += dt
        e = np.array([1.0, -2.0]) if k == 0 else np.zeros(2)  # one impulse at the first tick
        values.append(integ.add(e, dt, t))
    values = np.array(values)
    # the impulse counts for exactly n ticks (t - t0 < 400 ms), then is gone exactly
    np.testing.assert_allclose(values[:n], [[dt, -2 * dt]] * n, rtol=0, atol=0)
    np.testing.assert_array_equal(values[n:], 0.0)
    assert len(integ) == n
    # a constant error saturates at e * window
    integ.reset()
    for k in range(3 * n):
        v = integ.add([0.01, 0.02], dt, (k + 1) * dt)
    np.testing.assert_allclose(v, [0.01 * window, 0.02 * window], rtol=1e-12)


def test_sliding_integral_rejects_time_going_backwards():
    integ = SlidingIntegral(0.4)
    integ.add([0, 0], 0.005, 1.0)
    with pytest.raises(ValueError, match="backwards"):
        integ.add([0, 0], 0.005, 0.5)


def _simulate(tracker, x0, y0, t_end, dt=0.005, substeps=5):
    """Lagged LIPM on both axes, integrated with fine RK4 substeps, tracker at 1/dt."""
    A, B = state_matrices(tracker.omega, tracker.tp)
    X = np.array([x0, y0], dtype=float)  # rows: axis, cols: [c, cd, z]
    zero = np.zeros(2)
    hist = []
    for _k in range(int(round(t_end / dt))):
        cmd = tracker.update(zero, zero, zero, X[:, 0], X[:, 1], X[:, 2], dt)
        h = dt / substeps

        def f(S):
            return S @ A.T + np.outer(cmd, B)  # noqa: B023 (called within the iteration that defines it)

        for _ in range(substeps):
            k1 = f(X)
            k2 = f(X + 0.5 * h * k1)
            k3 = f(X + 0.5 * h * k2)
            k4 = f(X + h * k3)
            X = X + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        hist.append(X.copy())
    return np.array(hist)


def test_tracker_converges_on_both_axes_symmetrically():
    tr = ZmpComTracker()
    hist = _simulate(tr, [0.02, 0.0, 0.02], [-0.02, 0.0, -0.02], 4.0)
    np.testing.assert_allclose(hist[:, 0, :], -hist[:, 1, :], atol=1e-12)  # axes decoupled
    assert np.abs(hist[-1]).max() < 1e-4  # 2 cm error gone after 4 s
    assert np.abs(hist[:, 0, 0]).max() < 0.05  # no wild excursion


def test_tracker_returns_reference_when_measured_equals_reference():
    tr = ZmpComTracker()
    for _ in range(100):
        cmd = tr.update([0.1, 0.2], [0.01, -0.02], [0.05, 0.15], [0.1, 0.2], [0.01, -0.02], [0.05, 0.15], 0.005)
    np.testing.assert_allclose(cmd, [0.05, 0.15], atol=1e-15)


def test_tracker_offset_clamp_is_applied():
    tr = ZmpComTracker(ZmpComConfig(zmp_cmd_offset_limit=0.05))
    cmd = tr.update([0, 0], [0, 0], [0.0, 0.0], [1.0, -1.0], [0, 0], [0, 0], 0.005)
    np.testing.assert_allclose(cmd, [0.05, -0.05])


def test_bad_input_gives_clear_errors():
    with pytest.raises(ValueError, match="3 poles"):
        ZmpComTracker(ZmpComConfig(poles=(-1.0, -2.0)))
    tr = ZmpComTracker()
    with pytest.raises(ValueError, match="com_meas must be finite"):
        tr.update([0, 0], [0, 0], [0, 0], [np.nan, 0], [0, 0], [0, 0], 0.005)
    with pytest.raises(ValueError, match="2-vector"):
        tr.update([0, 0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0], 0.005)
    with pytest.raises(ValueError, match="dt"):
        tr.update([0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0], -0.005)


def test_windowed_integral_only_reduces_a_static_com_bias():
    """A constant bias b on the measured COM: with a pure integrator the measured COM
    error would vanish; the 400 ms window turns k_i into a finite extra gain k_i·W, so
    the static error is e = b (1 + k_r3) / (1 + k_r3 + k_r1 + k_i W) (measured: −0.71 b,
    against −0.96 b without the integral term)."""
    tr = ZmpComTracker()
    A, B = state_matrices(tr.omega, tr.tp)
    b, dt = 0.01, 0.005
    X = np.zeros(3)
    zero = np.zeros(2)
    for _ in range(int(8 / dt)):
        cmd = tr.update(zero, zero, zero, [X[0] + b, 0.0], [X[1], 0.0], [X[2], 0.0], dt)[0]
        for _ in range(4):  # RK2 substeps of the lagged LIPM
            h = dt / 4
            k1 = A @ X + B * cmd
            X = X + h * (A @ (X + 0.5 * h * k1) + B * cmd)
    k1_, k2_, k3_ = tr.k_r
    expected = b * (1 + k3_) / (1 + k3_ + k1_ + tr.k_i * CFG.window)
    assert (X[0] + b) == pytest.approx(expected, rel=1e-3)
    assert expected == pytest.approx(-0.709 * b, rel=1e-3)


def _sampled_radius(poles, discrete=False):
    from walking_control.pole_placement import (
        discrete_closed_loop,
        discrete_pole_placement_gains,
        pole_placement_gains,
    )

    if discrete:
        k_r, k_i = discrete_pole_placement_gains(poles, OMEGA, TP, CFG.dt)
    else:
        k_r, k_i = pole_placement_gains(poles, OMEGA, TP)
    return np.abs(np.linalg.eigvals(discrete_closed_loop(k_r, k_i, OMEGA, TP, CFG.dt))).max()


def test_the_fastest_stable_real_pole_is_about_minus_two_over_dt():
    lo, hi = -10.0, -1000.0  # stable, unstable
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _sampled_radius((-4.0, -4.0, mid, -OMEGA)) < 1 else (lo, mid)
    assert -2.0 / CFG.dt * 1.0 < lo < -2.0 / CFG.dt * 0.98  # about -398 1/s at 200 Hz
    ZmpComConfig(poles=(-4.0, -4.0, 0.995 * lo))  # just inside: accepted
    with pytest.raises(ValueError, match=r"make the loop sampled at dt = 0.005 s unstable .*-2/dt = -400 1/s"):
        ZmpComConfig(poles=(-4.0, -4.0, 1.005 * lo))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"poles": (-4.0, -4.0, -500.0)}, r"zmp_com.poles \(-4, -4, -500, -3.546\) 1/s make the loop sampled"),
        ({"poles": (-4.0, -4.0, -3.0, -450.0), "omega_pole": False}, r"spectral radius 1.\d+ >= 1"),
        ({"poles": (-300 + 300j, -300 - 300j, -3.0, -4.0), "omega_pole": False}, r"-300\+300j, -300-300j"),
        ({"poles": (-4.0, -4.0, 3.0)}, r"poles must have negative real parts"),
        ({"tp": -0.11}, r"tp must be a positive"),
        ({"window": -0.4}, r"window must be a positive"),
        ({"window": 0.005}, r"zmp_com.window must be longer than one tick \(> zmp_com.dt = 0.005 s\), got 0.005"),
    ],
)
def test_bad_gains_and_windows_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ZmpComConfig(**kwargs)


def test_values_just_inside_the_bounds_are_accepted():
    ZmpComConfig(window=0.0051)
    ZmpComConfig(poles=(-4.0, -4.0, -3.0, -390.0), omega_pole=False)
    # the discrete gains place the sampled poles at exp(λ dt): stable for any stable λ
    poles = (-4.0, -4.0, -1000.0)
    assert _sampled_radius((*poles, -OMEGA), discrete=True) < 1
    ZmpComConfig(poles=poles, discrete_gains=True)


def test_tracker_integral_is_the_sliding_integral_across_its_exact_resums():
    """Over 4500 ticks (more than 4096 samples forgotten: the exact re-sum runs inside the
    tracker's tick) the tracker's integral equals a SlidingIntegral fed the same COM
    errors at the same times, bit for bit, and the command is the law of it."""
    rng = np.random.default_rng(8)
    tr = ZmpComTracker(ZmpComConfig())
    integ = SlidingIntegral(tr.config.window)
    t, dt = 0.0, 0.005
    for _ in range(4500):
        c_r, cd_r, z_r, c_m, cd_m, z_m = (rng.normal(size=2) * 0.01 for _ in range(6))
        cmd = tr.update(c_r, cd_r, z_r, c_m, cd_m, z_m, dt)
        t += dt
        v = integ.add(c_m - c_r, dt, t)
        assert tr.integral.tolist() == v.tolist()
    assert integ._ring[2] < 4096 and tr._integral._ring[2] < 4096  # both re-summed
    o = -(tr.k_r[0] * (c_m - c_r) + tr.k_r[1] * (cd_m - cd_r) + tr.k_r[2] * (z_m - z_r)) - tr.k_i * v
    np.testing.assert_allclose(cmd, z_r + np.clip(o, -0.3, 0.3), rtol=0.0, atol=1e-15)
