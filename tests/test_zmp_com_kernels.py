"""walking_control.zmp_com_kernels: the sliding-window sample equals a queue of
time-stamped samples, the tracker's tick equals its law; bad inputs change nothing."""

import math
from collections import deque

import numpy as np
import pytest

from walking_control.zmp_com import SlidingIntegral, ZmpComTracker
from walking_control.zmp_com_kernels import track, window_add


def _ring(cap, dim=2):
    return np.empty(cap), np.empty((cap, dim)), np.zeros(3, dtype=np.int64), np.zeros(dim)


def test_window_add_equals_a_queue_of_samples():
    rng = np.random.default_rng(3)
    window = 0.05
    times, samples, ring, sums = _ring(64)
    queue: deque = deque()
    ref = np.zeros(2)
    t = 0.0
    for _ in range(500):
        dt = float(rng.uniform(0.001, 0.01))
        t += dt
        e = rng.normal(size=2)
        assert window_add(times, samples, ring, sums, e, dt, t, window) == 0
        queue.append((t, e * dt))
        ref = ref + e * dt
        while queue and t - queue[0][0] >= window - 1e-9 * max(1.0, abs(t)):
            ref = ref - queue.popleft()[1]
        np.testing.assert_array_equal(sums, ref)  # the same sums in the same order
        assert ring[1] == len(queue)
        kept = times[(ring[0] + np.arange(ring[1])) % 64]
        np.testing.assert_array_equal(kept, [s for s, _ in queue])


def test_window_add_refuses_going_back_and_a_full_buffer_unchanged():
    times, samples, ring, sums = _ring(2)
    e = np.array([1.0, 2.0])
    assert window_add(times, samples, ring, sums, e, 0.1, 1.0, 10.0) == 0
    state = (ring.copy(), sums.copy())
    assert window_add(times, samples, ring, sums, e, 0.1, 0.5, 10.0) == -2
    assert window_add(times, samples, ring, sums, e, 0.1, 1.1, 10.0) == 0
    state = (ring.copy(), sums.copy())
    assert window_add(times, samples, ring, sums, e, 0.1, 1.2, 10.0) == -3  # full
    np.testing.assert_array_equal(ring, state[0])
    np.testing.assert_array_equal(sums, state[1])


def test_track_is_the_law_and_refuses_bad_inputs():
    rng = np.random.default_rng(4)
    gains = np.array([3.1, 0.9, -0.4, 6.0, 0.05, 0.4])  # K_r, k_i, lim, window
    times, samples, ring, sums = _ring(8)
    out = np.empty(8)
    c_r, cd_r, z_r, c_m, cd_m, z_m = (rng.normal(size=2) * 0.02 for _ in range(6))
    assert track(c_r, cd_r, z_r, c_m, cd_m, z_m, 0.005, 0.005, gains, times, samples, ring, sums, out) == 0
    v = (c_m - c_r) * 0.005
    o = -(gains[0] * (c_m - c_r) + gains[1] * (cd_m - cd_r) + gains[2] * (z_m - z_r)) - gains[3] * v
    cmd = z_r + np.clip(o, -0.05, 0.05)
    np.testing.assert_allclose(out, np.concatenate([cmd, v, cmd, c_m - c_r]), rtol=0.0, atol=1e-15)
    assert out[4:6].tolist() == out[0:2].tolist()
    state = (ring.copy(), sums.copy(), out.copy())
    for bad in (np.array([np.nan, 0.0]), np.zeros(3)):
        assert track(c_r, cd_r, z_r, bad, cd_m, z_m, 0.005, 0.01, gains, times, samples, ring, sums, out) == -1
    assert track(c_r, cd_r, z_r, c_m, cd_m, z_m, -0.005, 0.01, gains, times, samples, ring, sums, out) == -1
    for a, b in zip(state, (ring, sums, out)):
        np.testing.assert_array_equal(a, b)
    ring[2] = 4096  # the exact re-sum is due: nothing done before it
    state = (ring.copy(), sums.copy(), out.copy(), times.copy())
    assert track(c_r, cd_r, z_r, c_m, cd_m, z_m, 0.005, 0.01, gains, times, samples, ring, sums, out) == -4
    for a, b in zip(state, (ring, sums, out, times)):
        np.testing.assert_array_equal(a, b)


def test_sliding_integral_grows_and_resums_exactly():
    """More samples in the window than the first buffer holds (it doubles), and the
    exact re-sum after 4096 removals (math.fsum of what the window holds)."""
    integ = SlidingIntegral(0.4)
    dt = 0.0005  # 800 samples in the window
    for k in range(4896):  # 4096 removals after the first 800
        v = integ.add([0.1, -0.3], dt, (k + 1) * dt)
    assert len(integ) == 800
    np.testing.assert_allclose(v, [0.1 * 0.4, -0.3 * 0.4], rtol=1e-9)
    assert integ._ring[2] >= 4096  # due: the next add re-sums first
    kept = integ._samples[(integ._ring[0] + np.arange(len(integ))) % len(integ._times)].copy()
    v = integ.add([0.0, 0.0], dt, 4897 * dt)  # re-sum, add 0, forget the oldest
    assert integ._ring[2] == 1
    exact = [math.fsum(kept[:, i].tolist()) for i in range(2)]
    assert v.tolist() == [(exact[i] + 0.0) - kept[0, i] for i in range(2)]


def test_tracker_takes_lists_and_explains_bad_inputs():
    tr, ref = ZmpComTracker(), ZmpComTracker()
    z = np.zeros(2)
    m = np.array([0.01, -0.02])
    np.testing.assert_array_equal(
        tr.update([0, 0], z, z, [0.01, -0.02], z, z, 0.005), ref.update(z, z, z, m, z, z, 0.005)
    )
    with pytest.raises(ValueError, match="com_meas"):
        tr.update(z, z, z, np.array([np.nan, 0.0]), z, z, 0.005)
    with pytest.raises(ValueError, match="dt"):
        tr.update(z, z, z, z, z, z, 0.0)
    with pytest.raises(ValueError, match="zmp_meas"):
        tr.update(z, z, z, z, z, np.zeros(3), 0.005)
