"""Walking pattern generator: ZMP tracking of the preview COM, swing boundary
conditions, plan validation (leg reach), file round trip."""
import json
import math

import numpy as np
import pytest

from walking_control.wpg import (
    MAX_STEP,
    Footstep,
    FootstepPlan,
    WalkingPattern,
    WpgConfig,
    swing_trajectory,
)

W2 = 9.81 / 0.78


@pytest.fixture(scope="module")
def paper_pattern():
    return WalkingPattern.generate(FootstepPlan.paper())


def test_paper_plan():
    p = FootstepPlan.paper()
    assert [s.side for s in p.steps] == ["right", "left", "right", "left"]
    np.testing.assert_allclose([s.x for s in p.steps], [0.2 / 3, 0.4 / 3, 0.2, 0.2], atol=1e-12)
    np.testing.assert_allclose([s.y for s in p.steps], [-0.085, 0.085, -0.085, 0.085], atol=1e-12)
    assert (p.ssp, p.dsp, p.com_height) == (1.0, 2.0, 0.78)
    assert p.initial_right == (0.0, -0.085, 0.0) and p.initial_left == (0.0, 0.085, 0.0)
    assert p.duration == pytest.approx(1 + 2 + 4 * 1 + 3 * 2 + 2 + 1)
    np.testing.assert_allclose(p.final_com(), [0.2, 0.0], atol=1e-12)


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


def test_swing_boundary_conditions():
    start, end, h, T = (0.0, -0.085, 0.1), (0.2, -0.1, -0.1), 0.05, 1.0
    for t, where in ((0.0, start), (T, end)):
        pos, vel, acc = swing_trajectory(start, end, h, T, t)
        np.testing.assert_allclose(pos, [where[0], where[1], 0.0, where[2]], atol=1e-15)
        np.testing.assert_allclose(vel, 0.0, atol=1e-15)
        np.testing.assert_allclose(acc, 0.0, atol=1e-15)
    pos, vel, _ = swing_trajectory(start, end, h, T, T / 2)
    assert pos[2] == pytest.approx(h, rel=1e-12)  # apex at mid-swing
    assert vel[2] == pytest.approx(0.0, abs=1e-12)
    # velocity and acceleration are the derivatives of the position
    for t in (0.1, 0.37, 0.8):
        e = 1e-6
        p1, v1, a1 = swing_trajectory(start, end, h, T, t)
        p0, v0, _ = swing_trajectory(start, end, h, T, t - e)
        p2, v2, _ = swing_trajectory(start, end, h, T, t + e)
        np.testing.assert_allclose((p2 - p0) / (2 * e), v1, atol=1e-7)
        np.testing.assert_allclose((v2 - v0) / (2 * e), a1, atol=1e-5)
    # yaw takes the short way round
    pos, *_ = swing_trajectory((0, 0, 3.1), (0, 0, -3.1), h, T, T / 2)
    assert abs(abs(pos[3]) - math.pi) < 1e-9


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


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(n_steps=3, step_length=0.40), f"leg reach of {MAX_STEP} m"),
        (dict(n_steps=3, step_length=0.1, step_width=0.05), r"width must be in \[0.1, 0.35\] m"),
        (dict(n_steps=3, step_length=0.1, step_width=0.40), r"width must be in \[0.1, 0.35\] m"),
        (dict(n_steps=3, step_length=0.05, turn=0.8), "0.6 rad"),
        (dict(n_steps=0), "n_steps must be an integer >= 1"),
        (dict(n_steps=3, ssp=0.0), "ssp must be > 0"),
        (dict(n_steps=3, dsp=float("nan")), "dsp must be finite"),
        (dict(n_steps=3, step_height=0.5), "step_height"),
        (dict(n_steps=3, first_side="middle"), "first_side"),
    ],
)
def test_plan_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FootstepPlan.from_steps(**kwargs)


def test_explicit_plan_errors():
    with pytest.raises(ValueError, match="alternate"):
        FootstepPlan([Footstep("right", 0.1, -0.085), Footstep("right", 0.2, -0.085)])
    with pytest.raises(ValueError, match="leg reach"):
        FootstepPlan([Footstep("left", 0.5, 0.085)])
    with pytest.raises(ValueError, match="side must be one of"):
        FootstepPlan([{"side": "up", "x": 0.1, "y": 0.085}])
    with pytest.raises(ValueError, match="at least one footstep"):
        FootstepPlan([])
    # the right foot crossing to the left of the left foot
    with pytest.raises(ValueError, match="width"):
        FootstepPlan([Footstep("right", 0.1, 0.2)])


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_file_round_trip(tmp_path, suffix):
    plan = FootstepPlan.from_steps(5, 0.06, turn=0.1, ssp=0.8, dsp=1.5, step_height=0.03)
    path = plan.save(tmp_path / f"plan{suffix}")
    back = FootstepPlan.load(path)
    assert back == plan
    assert not list(tmp_path.glob("*.tmp"))  # atomic write leaves no temp file


def test_file_layouts_and_errors(tmp_path):
    (tmp_path / "a.toml").write_text('[plan]\nn_steps = 4\nstep_length = 0.0666666666666666667\n')
    assert FootstepPlan.load(tmp_path / "a.toml").steps[-1].x == pytest.approx(0.2)
    (tmp_path / "b.json").write_text(json.dumps({"preset": "paper"}))
    assert FootstepPlan.load(tmp_path / "b.json") == FootstepPlan.paper()
    (tmp_path / "c.toml").write_text("ssp = 1.0\nbogus = 2\n[[steps]]\nside='left'\nx=0.1\ny=0.085\n")
    with pytest.raises(ValueError, match="unknown plan keys.*bogus"):
        FootstepPlan.load(tmp_path / "c.toml")
    (tmp_path / "d.toml").write_text("ssp = [")
    with pytest.raises(ValueError, match="not a valid TOML"):
        FootstepPlan.load(tmp_path / "d.toml")
    with pytest.raises(ValueError, match=".toml or .json"):
        FootstepPlan.load(tmp_path / "e.yaml")
    with pytest.raises(ValueError, match="cannot read"):
        FootstepPlan.load(tmp_path / "missing.toml")


def test_plot_writes_a_png(tmp_path):
    wp = WalkingPattern(FootstepPlan.from_steps(2, 0.05, initial_dsp=1.0, final_dsp=1.0))
    out = wp.plot(tmp_path / "pattern.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_dsp_stance_is_the_nearer_foot_with_a_stated_tie_rule(paper_pattern):
    wp = paper_pattern
    p = wp.plan
    assert wp.sample(0.0).stance == "left"  # standing: the first stance foot (right swings first)
    assert wp.sample(p.initial_hold + 0.1).stance == "left"  # ZMP on its way to the left foot
    t_dsp1 = p.initial_hold + p.initial_dsp + p.ssp  # right foot just landed, ZMP goes right
    assert wp.sample(t_dsp1 + 0.1 * p.dsp).stance == "left"
    assert wp.sample(t_dsp1 + 0.9 * p.dsp).stance == "right"
    assert wp.sample(wp.duration).stance == "right"  # the end: the last SSP's stance foot
