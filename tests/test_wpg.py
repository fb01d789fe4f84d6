"""walking_control.wpg: ZMP tracking of the preview COM, exact sampling between ticks,
feet, phases and contacts, the DSP stance rule (the plan: test_footsteps.py; the swing:
test_swing.py; the figure: test_pattern_plot.py)."""

import numpy as np
import pytest

from walking_control.wpg import (
    FootstepPlan,
    WalkingPattern,
    WpgConfig,
)

W2 = 9.81 / 0.78


@pytest.fixture(scope="module")
def paper_pattern():
    return WalkingPattern.generate(FootstepPlan.paper())


def test_zmp_of_the_com_follows_the_reference_within_5mm(paper_pattern):
    wp = paper_pattern
    c, dt = wp.com, wp.dt
    cdd = (c[2:] - 2 * c[1:-1] + c[:-2]) / dt**2  # independent of the model's own c̈
    zmp = c[1:-1] - cdd / W2
    err = np.abs(zmp - wp.zmp_ref[1:-1])
    assert err.max() < 0.005  # measured: 0.11 mm on x, 1.6 mm on y
    np.testing.assert_allclose(wp.zmp_tracking_error, err.max(axis=0), atol=2e-4)  # FD vs exact c̈
    # and the COM ends at rest between the final feet
    np.testing.assert_allclose(wp.final_com, wp.plan.final_com(), atol=1e-3)
    assert np.abs(wp.comd[-1]).max() < 1e-3


def test_sample_between_ticks_is_the_exact_cubic(paper_pattern):
    wp = paper_pattern
    rng = np.random.default_rng(0)
    for t in rng.uniform(0, wp.duration, 200):
        s = wp.sample(t)
        assert np.abs(s.com - s.comdd / W2 - s.zmp).max() < 0.005
    # continuity of position, velocity, acceleration across a tick
    k = 1234
    a, b = wp.sample(k * wp.dt - 1e-9), wp.sample(k * wp.dt + 1e-9)
    np.testing.assert_allclose(a.com, b.com, atol=1e-10)
    np.testing.assert_allclose(a.comd, b.comd, atol=1e-8)
    np.testing.assert_allclose(a.comdd, b.comdd, atol=1e-6)


def test_without_an_initial_hold_the_start_is_not_trackable():
    # the COM starts at rest: the preview controller needs time to get it moving
    # before the first transfer (documented in the module docstring)
    hold = WalkingPattern(FootstepPlan.from_steps(2, 0.05, initial_hold=1.0))
    none = WalkingPattern(FootstepPlan.from_steps(2, 0.05, initial_hold=0.0))
    assert hold.zmp_tracking_error.max() < 0.005 < none.zmp_tracking_error.max()


def test_a_short_preview_tracks_worse():
    plan = FootstepPlan.from_steps(3, 0.1)
    err = {}
    for horizon in (1.6, 0.3):
        wp = WalkingPattern(plan, WpgConfig(preview_time=horizon))
        err[horizon] = np.abs(wp.zmp_model - wp.zmp_ref).max()
    assert err[1.6] < 0.005 < err[0.3]


def test_pattern_feet_phases_and_contacts(paper_pattern):
    wp = paper_pattern
    p = wp.plan
    t_lift = p.initial_hold + p.initial_dsp  # first SSP: right foot swings
    s = wp.sample(t_lift + 0.5)
    assert s.phase == "ssp" and s.stance == "left"
    assert not s.contact_right and s.contact_left
    assert s.foot_right[2] == pytest.approx(p.step_height)
    np.testing.assert_allclose(s.foot_left, [0, 0.085, 0, 0], atol=1e-15)
    # lift-off / touch-down: on the ground, at rest
    for t, x in ((t_lift + 1e-9, 0.0), (t_lift + p.ssp - 1e-9, 0.2 / 3)):
        s = wp.sample(t)
        np.testing.assert_allclose(s.foot_right, [x, -0.085, 0.0, 0.0], atol=1e-9)
        assert np.abs(s.foot_right_vel).max() < 1e-7
    s = wp.sample(t_lift + p.ssp + 0.3)
    assert s.phase == "dsp" and s.contact_right and s.contact_left
    assert wp.sample(0.0).phase == "dsp"
    # the swing never touches down early: z > 0 strictly inside every SSP (z = 0 only
    # at the lift-off sample of each of the 4 SSPs)
    z = np.r_[wp.foot_right[~wp.contact[:, 0], 2], wp.foot_left[~wp.contact[:, 1], 2]]
    assert np.all(z >= 0) and np.sum(z == 0) == 4
    assert np.all(wp.contact[wp.phase == "dsp"])
    # pose(): (x, y, yaw) for the distribution
    np.testing.assert_allclose(s.pose("right"), [0.2 / 3, -0.085, 0.0], atol=1e-12)


def test_sample_holds_outside_and_rejects_nan(paper_pattern):
    wp = paper_pattern
    end = wp.sample(wp.duration)
    after = wp.sample(wp.duration + 5.0)
    np.testing.assert_allclose(after.com, end.com)
    np.testing.assert_allclose(after.foot_left, end.foot_left)
    before = wp.sample(-1.0)
    np.testing.assert_allclose(before.com, wp.com[0])
    with pytest.raises(ValueError, match="finite"):
        wp.sample(float("nan"))


def test_turning_walk():
    plan = FootstepPlan.from_steps(6, 0.08, turn=0.15, step_width=0.18)
    assert plan.steps[-1].yaw == pytest.approx(0.15 * 5)
    assert plan.steps[-2].yaw == pytest.approx(0.15 * 5)
    wp = WalkingPattern(plan)
    assert np.abs(wp.zmp_model - wp.zmp_ref).max() < 0.005
    # the yaw of a swinging foot moves monotonically to its footstep
    np.testing.assert_allclose(wp.foot_left[-1, 3], 0.75, atol=1e-12)


def test_dsp_stance_is_the_nearer_foot_with_a_stated_tie_rule(paper_pattern):
    wp = paper_pattern
    p = wp.plan
    assert wp.sample(0.0).stance == "left"  # standing: the first stance foot (right swings first)
    assert wp.sample(p.initial_hold + 0.1).stance == "left"  # ZMP on its way to the left foot
    t_dsp1 = p.initial_hold + p.initial_dsp + p.ssp  # right foot just landed, ZMP goes right
    assert wp.sample(t_dsp1 + 0.1 * p.dsp).stance == "left"
    assert wp.sample(t_dsp1 + 0.9 * p.dsp).stance == "right"
    assert wp.sample(wp.duration).stance == "right"  # the end: the last SSP's stance foot
