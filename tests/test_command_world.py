"""Feet targets: reference ∘ sole offset, and the command-world offsets of the online pattern."""

import numpy as np
import pinocchio as pin

from walking_control.command_world import CommandWorld, foot_target


def test_foot_target_composes_reference_and_offset_in_the_sole_frame():
    foot = [0.3, -0.1, 0.02, np.pi / 2]  # facing +y
    X0 = foot_target(pin, foot, None)
    np.testing.assert_allclose(X0.translation, foot[:3], atol=1e-15)
    np.testing.assert_allclose(X0.rotation[:, 0], [0.0, 1.0, 0.0], atol=1e-15)
    # 1 cm forward in the sole frame is +y in the world; a 0.1 rad roll tilts the sole's
    # z axis toward the world's +x (R_z(π/2) R_x(0.1) e_z = (sin 0.1, 0, cos 0.1))
    X = foot_target(pin, foot, [0.01, 0.0, -0.002, 0.1, 0.0, 0.0])
    np.testing.assert_allclose(X.translation, [0.3, -0.09, 0.018], atol=1e-15)
    np.testing.assert_allclose(X.rotation[:, 2], [np.sin(0.1), 0.0, np.cos(0.1)], atol=1e-15)
    np.testing.assert_allclose(X.rotation[:, 0], [0.0, 1.0, 0.0], atol=1e-15)


def test_touchdown_keeps_the_landed_foot_command_and_a_swing_moves_toward_the_body_offset():
    cw = CommandWorld(0.005, "body")
    XR = pin.SE3(np.eye(3), np.array([0.0, -0.1, 0.0]))
    XL = pin.SE3(np.eye(3), np.array([0.0, 0.1, 0.0]))
    base = np.array([0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 1.0])
    a, b = cw.targets(XR, XL, None, None, base, base, 0)
    # identity offsets before anything happened (the targets as (4, 4) matrices)
    assert np.array_equal(a, XR.homogeneous) and np.array_equal(b, XL.homogeneous)
    # the right foot swings while the command's base is 2 cm ahead of the estimate
    ahead = base.copy()
    ahead[0] += 0.02
    for k in range(1, 201):
        a, _ = cw.targets(XR, XL, "right", k / 200, ahead, base, 0)
    # at the end of the swing H = M (low-passed over 50 ms: converged after 1 s)
    np.testing.assert_allclose(a[:3, 3], XR.translation + [0.02, 0.0, 0.0], atol=1e-9)
    # it lands where the plan put it, 1 cm short: its command does not jump
    XR_landed = pin.SE3(np.eye(3), np.array([-0.01, -0.1, 0.0]))
    c, _ = cw.targets(XR_landed, XL, None, None, ahead, base, 1)
    np.testing.assert_allclose(c[:3, 3], a[:3, 3], atol=1e-12)


def test_feet_is_targets_of_the_feet_matrices_through_swings_and_touchdowns():
    """CommandWorld.feet (one kernel for both feet) equals targets(foot_matrix(...)) bit
    for bit over swings and touchdowns of both feet; feet_matrices without H equals
    foot_matrix, also for inputs the kernel does not take (lists, no offset)."""
    from walking_control.command_world import feet_matrices, foot_matrix

    rng = np.random.default_rng(2)
    a, b = CommandWorld(0.005, "body"), CommandWorld(0.005, "body")
    base = np.array([0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 1.0])
    schedule = [(None, None, 0)] * 3 + [("right", k / 20, 0) for k in range(1, 21)] + [(None, None, 1)]
    schedule += [(None, None, 0)] * 2 + [("left", k / 20, 0) for k in range(1, 21)] + [(None, None, 2), (None, None, 0)]
    for side, progress, touchdown in schedule:
        fR, fL = rng.normal(size=4) * 0.1, rng.normal(size=4) * 0.1
        oR, oL = rng.normal(size=6) * 1e-3, rng.normal(size=6) * 1e-3
        est = base + np.r_[rng.normal(size=3) * 0.01, 0.0, 0.0, 0.0, 0.0]
        got = a.feet(fR, fL, oR, oL, side, progress, base, est, touchdown)
        want = b.targets(foot_matrix(fR, oR), foot_matrix(fL, oL), side, progress, base, est, touchdown)
        assert got[0].tolist() == want[0].tolist() and got[1].tolist() == want[1].tolist()
    assert not a._H_identity[0] and not a._H_identity[1]
    fR, fL, oR = [0.1, -0.1, 0.0, 0.2], np.array([0.0, 0.1, 0.0, -0.1]), np.full(6, 1e-3)
    for X, want in zip(feet_matrices(fR, fL, oR, None), (foot_matrix(fR, oR), foot_matrix(fL, None))):
        assert X.tolist() == want.tolist()
    for X, want in zip(feet_matrices(np.array(fR), fL, oR, None), (foot_matrix(fR, oR), foot_matrix(fL, None))):
        assert X.tolist() == want.tolist()
