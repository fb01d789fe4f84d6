"""Metrics on hand-made logs whose answers are known."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.metrics import (
    FOOT_LENGTH,
    FOOT_WIDTH,
    compute_metrics,
    convex_hull,
    distance_outside,
    footprint_corners,
    measured_zmp,
)

MG = 39.0 * 9.81


def _rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def standing_logs(n=100, dt=0.005):
    """Both feet flat at y = ±0.085, weight split evenly, CoPs at the sole centres."""
    t = np.arange(n) * dt
    truth = {
        "t": t,
        "com": np.tile([0.02, 0.0, 0.78], (n, 1)),
        "pelvis_pos": np.tile([0.0, 0.0, 0.70], (n, 1)),
        "non_sole_contact": np.zeros(n, bool),
    }
    for foot, y in (("right", -0.085), ("left", 0.085)):
        truth[f"{foot}.sole_pos"] = np.tile([0.0, y, 0.0], (n, 1))
        truth[f"{foot}.sole_R"] = np.tile(np.eye(3), (n, 1, 1))
        truth[f"{foot}.force"] = np.tile([0.0, 0.0, MG / 2], (n, 1))
        truth[f"{foot}.cop"] = np.tile([0.0, y, 0.0], (n, 1))
    ctrl = {
        "t": t,
        "com_ref": np.zeros((n, 2)),
        "zmp_ref": np.tile([0.01, 0.0], (n, 1)),
        "com_meas": np.tile([0.0, 0.0], (n, 1)),
    }
    return truth, ctrl


def test_standing_known_errors_and_success():
    truth, ctrl = standing_logs()
    m = compute_metrics(
        truth, ctrl, final_com_ref=[0.0, 0.0, 0.78], plan_completed=True, wall_time_s=0.25, sim_time_s=0.5
    )
    assert m.com_rms_error_m == pytest.approx(0.02, abs=1e-12)
    assert m.zmp_rms_error_m == pytest.approx(0.01, abs=1e-12)
    assert m.observer_com_rms_error_m == pytest.approx(0.02, abs=1e-12)
    assert m.max_zmp_outside_support_m == 0.0
    # True ZMP at (0, 0); the hull of both feet spans x in [-0.112, 0.112] and y in
    # [-0.15, 0.15]: the nearest edges are the toe and heel lines, 0.112 m away.
    assert m.min_zmp_margin_m == pytest.approx(FOOT_LENGTH / 2)
    assert m.final_com_error_m == pytest.approx(0.02)
    assert m.min_pelvis_height_m == pytest.approx(0.70)
    assert m.rtf == pytest.approx(2.0)
    assert m.success and not m.fell and m.failure == ""
    d = m.to_dict()
    assert d["success"] is True and d["sim_time_s"] == 0.5


def test_failures_are_detected_and_named():
    truth, ctrl = standing_logs()
    truth["pelvis_pos"][50:, 2] = 0.3
    truth["non_sole_contact"][60] = True
    truth["com"][-1, :2] = [0.10, 0.0]
    m = compute_metrics(truth, ctrl, final_com_ref=[0.0, 0.0], plan_completed=False, wall_time_s=1.0)
    assert m.fell and not m.success and m.non_sole_contact
    assert m.min_pelvis_height_m == pytest.approx(0.3)
    assert m.final_com_error_m == pytest.approx(0.10)
    for words in ("plan not completed", "fell", "other than the soles", "final COM 10.0 cm"):
        assert words in m.failure
    # Only the final-COM criterion failing still fails.
    truth, ctrl = standing_logs()
    m = compute_metrics(truth, ctrl, final_com_ref=[0.09, 0.0], plan_completed=True, wall_time_s=1.0)
    assert not m.success and m.failure.startswith("final COM 7.0 cm")


def test_zmp_outside_single_support_foot():
    truth, ctrl = standing_logs()  # no controller zmp_meas: the true ZMP is checked
    # Single support on the right foot, its CoP 3 cm ahead of the toe: 3 cm outside.
    truth["left.force"][10] = 0.0
    truth["right.force"][10] = [0.0, 0.0, MG]
    truth["right.cop"][10] = [FOOT_LENGTH / 2 + 0.03, -0.085, 0.0]
    # Single support on the right foot with the ZMP between the feet: 2 cm outside
    # (0.085 - 0.13 / 2); inside the hull of the two feet when both carry load.
    truth["left.force"][20] = [0.0, 0.0, 5.0]  # below the 10 N contact threshold
    truth["right.force"][20] = [0.0, 0.0, MG]
    truth["right.cop"][20] = [0.0, 0.0, 0.0]
    m = compute_metrics(truth, ctrl, final_com_ref=[0, 0], plan_completed=True, wall_time_s=1.0)
    assert m.max_zmp_outside_support_m == pytest.approx(0.03, abs=1e-12)
    truth["right.cop"][10] = [0.0, -0.085, 0.0]
    m = compute_metrics(truth, ctrl, final_com_ref=[0, 0], plan_completed=True, wall_time_s=1.0)
    zmp20 = (MG * 0.0 + 5.0 * 0.085) / (MG + 5.0)
    assert m.max_zmp_outside_support_m == pytest.approx(0.085 - FOOT_WIDTH / 2 + zmp20, abs=1e-12)


def test_measured_zmp_is_force_weighted_and_undefined_in_flight():
    fr = np.array([[0, 0, 300.0], [0, 0, 0.0], [0, 0, 1.0]])
    fl = np.array([[0, 0, 100.0], [0, 0, 0.0], [0, 0, 1.0]])
    cr = np.array([[0.1, -0.1, 0], [0, 0, 0], [0, 0, 0]])
    cl = np.array([[-0.1, 0.1, 0], [0, 0, 0], [0, 0, 0]])
    z = measured_zmp(fr, cr, fl, cl, min_total_fz=20.0)
    assert z[0] == pytest.approx([0.05, -0.05])
    assert np.all(np.isnan(z[1])) and np.all(np.isnan(z[2]))


def test_geometry_helpers():
    c = footprint_corners([1.0, 2.0, 0.0], _rot_z(np.pi / 2), length=0.2, width=0.1)
    # Yawed by 90°: the footprint's long side is along y.
    assert np.ptp(c[:, 0]) == pytest.approx(0.1) and np.ptp(c[:, 1]) == pytest.approx(0.2)
    assert c.mean(axis=0) == pytest.approx([1.0, 2.0])
    hull = convex_hull([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    assert len(hull) == 4
    area = 0.5 * abs(np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1]))
    assert area == pytest.approx(1.0)
    assert distance_outside([0.5, 0.5], hull) == 0.0
    assert distance_outside([1.0, 0.3], hull) == 0.0  # on the boundary
    assert distance_outside([2.0, 0.5], hull) == pytest.approx(1.0)
    assert distance_outside([2.0, 2.0], hull) == pytest.approx(np.sqrt(2.0))
    # Random points: inside ⇔ distance 0, and the distance is to the nearest edge.
    rng = np.random.default_rng(0)
    for p in rng.uniform(-1, 2, size=(50, 2)):
        inside = (0 <= p[0] <= 1) and (0 <= p[1] <= 1)
        d = distance_outside(p, hull)
        expected = 0.0 if inside else np.hypot(max(0, -p[0], p[0] - 1), max(0, -p[1], p[1] - 1))
        assert d == pytest.approx(expected, abs=1e-12)


def test_bad_logs_raise_clear_errors():
    truth, ctrl = standing_logs()
    del ctrl["zmp_ref"]
    with pytest.raises(ValueError, match="lacks 'zmp_ref'"):
        compute_metrics(truth, ctrl, [0, 0], True, 1.0)
    truth, ctrl = standing_logs()
    ctrl["com_ref"] = ctrl["com_ref"][:-1]
    with pytest.raises(ValueError, match="same ticks"):
        compute_metrics(truth, ctrl, [0, 0], True, 1.0)


def test_measured_zmp_of_the_controller_against_true_support():
    truth, ctrl = standing_logs()
    # The controller believes the ZMP is 4 cm beyond the toes at tick 5 (e.g. its
    # foot estimate is off), while the true contact ZMP stays at the centre.
    ctrl["zmp_meas"] = np.zeros((100, 2))
    ctrl["zmp_meas"][5] = [FOOT_LENGTH / 2 + 0.04, 0.0]
    # At tick 7 only the right foot carries load, with its CoP 1 cm inside the toe edge.
    truth["left.force"][7] = 0.0
    truth["right.force"][7] = [0.0, 0.0, MG]
    truth["right.cop"][7] = [FOOT_LENGTH / 2 - 0.01, -0.085, 0.0]
    m = compute_metrics(truth, ctrl, [0, 0], True, 1.0)
    assert m.max_zmp_outside_support_m == pytest.approx(0.04)
    assert m.min_zmp_margin_m == pytest.approx(0.01)


def test_support_margin_signs():
    from cosim.metrics import support_margin

    hull = convex_hull([[0, 0], [2, 0], [2, 1], [0, 1]])
    assert support_margin([1.0, 0.5], hull) == pytest.approx(0.5)
    assert support_margin([1.9, 0.5], hull) == pytest.approx(0.1)
    assert support_margin([3.0, 0.5], hull) == pytest.approx(-1.0)
    assert support_margin([2.0, 0.5], hull) == 0.0
