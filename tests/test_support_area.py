"""Support areas: polygon projection, chords, the reduced DSP hull, SSP projection, yawed feet."""

import math

import numpy as np
import pytest

from walking_control.support_area import (
    closest_point_in_polygon,
    foot_polygon,
    line_segment_in_polygon,
    perpendicular_segments,
    project_zmp,
    reduced_support_hull,
)

L, W = 0.224, 0.13


def _rot(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def _boundary_samples(poly, k=4000):
    pts = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        s = np.linspace(0, 1, k)[:, None]
        pts.append(a + s * (b - a))
    return np.vstack(pts)


def test_polygon_projection_leaves_inside_points_and_sends_outside_ones_to_nearest_boundary():
    rng = np.random.default_rng(3)
    for _ in range(60):
        c, yaw = rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi)
        poly = foot_polygon(c, yaw, L, W)
        local = rng.uniform(-0.2, 0.2, 2)
        p = c + local
        q = closest_point_in_polygon(p, poly)
        inside = abs((_rot(-yaw) @ local)[0]) <= L / 2 and abs((_rot(-yaw) @ local)[1]) <= W / 2
        if inside:
            np.testing.assert_array_equal(q, p)
        else:
            samples = _boundary_samples(poly)
            dmin = np.min(np.linalg.norm(samples - p, axis=1))
            assert np.linalg.norm(q - p) <= dmin + 1e-12
            assert np.linalg.norm(q - p) >= dmin - 1e-4  # sampling resolution
            # q on the boundary: in the polygon, not strictly inside
            ql = _rot(-yaw) @ (q - c)
            assert max(abs(ql[0]) - L / 2, abs(ql[1]) - W / 2) == pytest.approx(0.0, abs=1e-12)


def test_line_segment_in_polygon_is_the_chord():
    poly = foot_polygon([0, 0], 0.0, L, W)
    P1, P2 = line_segment_in_polygon([0.0, 0.0], [0.0, 1.0], poly)
    np.testing.assert_allclose(P1, [0, -W / 2], atol=1e-15)
    np.testing.assert_allclose(P2, [0, W / 2], atol=1e-15)
    # a yawed foot: the chord through the centre along y is longer than the width
    P1, P2 = line_segment_in_polygon([0.0, 0.0], [0.0, 1.0], foot_polygon([0, 0], 0.3, L, W))
    assert np.linalg.norm(P2 - P1) == pytest.approx(W / math.cos(0.3), rel=1e-12)
    with pytest.raises(ValueError, match="does not cross"):
        line_segment_in_polygon([1.0, 1.0], [0.0, 1.0], poly)


def test_dsp_projection_inside_hull_unchanged_and_outside_to_nearest_hull_point():
    rng = np.random.default_rng(4)
    pose_R, pose_L = np.array([0.0, -0.085, 0.1]), np.array([0.12, 0.085, -0.2])
    hull = reduced_support_hull(pose_R, pose_L, L, W)
    u = (pose_L[:2] - pose_R[:2]) / np.linalg.norm(pose_L[:2] - pose_R[:2])
    for _ in range(200):
        z = rng.uniform([-0.2, -0.25], [0.35, 0.25])
        zs, support = project_zmp(z, "dsp", None, pose_R, pose_L, L, W)
        t = (z - pose_R[:2]) @ u / np.linalg.norm(pose_L[:2] - pose_R[:2])
        if t < 0:
            assert support == "right"
            np.testing.assert_allclose(zs, closest_point_in_polygon(z, foot_polygon(pose_R[:2], pose_R[2], L, W)))
        elif t > 1:
            assert support == "left"
            np.testing.assert_allclose(zs, closest_point_in_polygon(z, foot_polygon(pose_L[:2], pose_L[2], L, W)))
        else:
            assert support == "both"
            dmin = np.min(np.linalg.norm(_boundary_samples(hull) - z, axis=1))
            inside = all(
                (hull[(i + 1) % 4] - hull[i])[0] * (z - hull[i])[1]
                - (hull[(i + 1) % 4] - hull[i])[1] * (z - hull[i])[0]
                >= 0
                for i in range(4)
            )
            if inside:
                np.testing.assert_array_equal(zs, z)
            else:
                assert np.linalg.norm(zs - z) == pytest.approx(dmin, abs=1e-4)


def test_ssp_projection_onto_the_stance_foot():
    pose_R, pose_L = np.array([0.0, -0.085, 0.0]), np.array([0.1, 0.085, 0.0])
    zs, support = project_zmp([0.3, 0.0], "ssp", "right", pose_R, pose_L, L, W)
    assert support == "right"
    np.testing.assert_allclose(zs, [L / 2, -0.085 + W / 2])
    zs, support = project_zmp([0.1, 0.1], "ssp", "left", pose_R, pose_L, L, W)
    np.testing.assert_array_equal(zs, [0.1, 0.1])
    with pytest.raises(ValueError, match="stance"):
        project_zmp([0, 0], "ssp", "both", pose_R, pose_L, L, W)


def test_fast_rectangle_chords_match_generic_clipping():
    rng = np.random.default_rng(7)
    for _ in range(50):
        pose_R = np.array([*rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi)])
        pose_L = np.array(
            [
                *(pose_R[:2] + rng.uniform(0.1, 0.3) * np.array([math.cos(a := rng.uniform(-3, 3)), math.sin(a)])),
                rng.uniform(-math.pi, math.pi),
            ]
        )
        n = pose_L[:2] - pose_R[:2]
        n = np.array([-n[1], n[0]]) / np.linalg.norm(n)
        seg_R, seg_L = perpendicular_segments(pose_R, pose_L, L, W, 0.01)
        for seg, pose in ((seg_R, pose_R), (seg_L, pose_L)):
            P1, P2 = line_segment_in_polygon(pose[:2], n, foot_polygon(pose[:2], pose[2], L, W, 0.01))
            np.testing.assert_allclose(seg[0], P1, atol=1e-12)
            np.testing.assert_allclose(seg[1], P2, atol=1e-12)
