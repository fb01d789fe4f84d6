"""OnlinePattern: the offline pattern until something happens; replanning at touchdown
(timing shifts, measured feet, planned world poses kept), waiting for the ground, safe stop."""

import numpy as np
import pytest

from walking_control.online_wpg import OnlinePattern
from walking_control.wpg import FootstepPlan, WalkingPattern, WpgConfig

DT = 0.005


@pytest.fixture(scope="module")
def plan():
    return FootstepPlan.paper()


def _feet(pattern, side=None, pose=None):
    seg = pattern.segment
    h = seg.heights or {"right": 0.0, "left": 0.0}
    feet = {s: (seg.feet[s][0], seg.feet[s][1], h[s], seg.feet[s][2]) for s in ("right", "left")}
    if side is not None:
        feet[side] = pose
    return feet


def _walk(p, plan, land, t_end=None):
    """Step the pattern; ``land(k, t, side, progress)`` returns a landing pose or None."""
    samples = []
    t_end = p.duration if t_end is None else t_end
    k = 0
    while k * DT <= t_end + 1e-9 and k < 20000:
        t = k * DT
        side, prog = p.swing(t)
        if side is not None:
            pose = land(p.next_step, t, side, prog)
            if pose is not None:
                p.touchdown(t, side, _feet(p, side, pose))
        samples.append(p.sample(t))
        k += 1
        t_end = p.duration if t_end is None else t_end
    return samples


def test_offline_mode_reproduces_the_offline_pattern(plan):
    p = OnlinePattern(plan, WpgConfig(online=False))
    off = WalkingPattern(plan)
    for k in range(0, len(off.t), 7):
        a, b = p.sample(off.t[k]), off.sample(off.t[k])
        for name in ("com", "comd", "comdd", "zmp", "foot_right", "foot_left"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=1e-12, err_msg=name)
        assert (a.phase, a.stance, a.contact_right, a.contact_left) == (
            b.phase,
            b.stance,
            b.contact_right,
            b.contact_left,
        )
    assert p.duration == off.duration and p.replans == 0


def test_on_time_landings_at_the_plan_keep_the_plan(plan):
    p = OnlinePattern(plan, WpgConfig())
    off = WalkingPattern(plan)

    def land(k, t, side, prog):
        return (plan.steps[k].x, plan.steps[k].y, 0.0, plan.steps[k].yaw) if prog >= 1.0 - 1e-9 else None

    samples = _walk(p, plan, land)
    assert p.replans == 4 and p.duration == pytest.approx(off.duration, abs=1e-9)
    com = np.array([s.com for s in samples])
    ref = np.array([off.sample(s.t).com for s in samples])
    # only the integral of the preview restarts at each replan: sub-millimetre
    assert np.abs(com - ref).max() < 1e-3
    assert all(e["timing"] == "on_time" for e in p.events if e["event"] == "touchdown")
    np.testing.assert_allclose(p.final_com, plan.final_com(), atol=1e-12)


def test_early_landing_starts_the_double_support_now_from_the_measured_foot(plan):
    p = OnlinePattern(plan, WpgConfig())
    landed = (0.05, -0.095, 0.008, 0.02)  # 1.7 cm short, 1 cm out, on an 8 mm stone

    def land(k, t, side, prog):
        return landed if (k == 0 and prog >= 0.8) else None

    t_land = plan.initial_hold + plan.initial_dsp + 0.8 * plan.ssp
    _walk(p, plan, land, t_end=t_land + 0.5)
    ev = [e for e in p.events if e["event"] == "touchdown"][0]
    assert ev["timing"] == "early" and ev["delay_s"] == pytest.approx(-0.2 * plan.ssp, abs=DT)
    # the walk ends 0.2 s earlier; the rest keeps its planned world poses
    assert p.duration == pytest.approx(plan.duration - 0.2, abs=DT)
    s = p.sample(t_land + 0.5)
    assert s.phase == "dsp" and s.contact_right and s.contact_left
    np.testing.assert_allclose(s.foot_right, [0.05, -0.095, 0.008, 0.02])
    seg = p.segment
    assert seg.zmp_from.tolist() == pytest.approx([plan.initial_left[0], plan.initial_left[1]])
    assert seg.zmp_to.tolist() == pytest.approx([0.05, -0.095])
    # the next swing (left) starts where the left foot is and goes to its planned pose,
    # level with the stance foot (terrain-blind)
    nxt = p._segs[1]
    assert nxt.phase == "ssp" and nxt.swing == "left"
    assert nxt.swing_to == plan.steps[1].pose and nxt.heights["right"] == pytest.approx(0.008)


def test_late_landing_waits_with_the_zmp_on_the_stance_foot(plan):
    cfg = WpgConfig()
    p = OnlinePattern(plan, cfg)
    t_end_swing = plan.initial_hold + plan.initial_dsp + plan.ssp
    wait = 0.1

    def land(k, t, side, prog):
        return (plan.steps[0].x, plan.steps[0].y, -0.004, 0.0) if (k == 0 and t >= t_end_swing + wait - 1e-9) else None

    samples = _walk(p, plan, land, t_end=t_end_swing + wait - DT)
    s = samples[-1]
    assert p.waiting and s.phase == "ssp" and not s.contact_right
    # from the first tick past the swing's end the foot keeps going down below its planned
    # height, and the ZMP stays on the stance foot
    assert s.foot_right[2] == pytest.approx(-cfg.search_speed * (wait - DT), abs=1e-9)
    np.testing.assert_allclose(s.zmp, plan.initial_left[:2], atol=1e-12)
    assert p.duration == pytest.approx(plan.duration + wait - DT, abs=1e-9)  # the delay so far
    _walk_from = p.swing(t_end_swing + wait)
    p.touchdown(t_end_swing + wait, "right", _feet(p, "right", (plan.steps[0].x, plan.steps[0].y, -0.004, 0.0)))
    ev = [e for e in p.events if e["event"] == "touchdown"][0]
    assert ev["timing"] == "late" and ev["delay_s"] == pytest.approx(wait, abs=1.5 * DT)
    assert not p.waiting and p.duration == pytest.approx(plan.duration + wait, abs=DT)
    assert _walk_from[0] == "right" and _walk_from[1] > 1.0


def test_the_wait_expires_after_max_wait(plan):
    cfg = WpgConfig(max_wait=0.2, search_depth=0.005)
    p = OnlinePattern(plan, cfg)
    t_end_swing = plan.initial_hold + plan.initial_dsp + plan.ssp
    s = _walk(p, plan, lambda *a: None, t_end=t_end_swing + 0.3)[-1]
    assert p.wait_expired(t_end_swing + 0.3) and not p.wait_expired(t_end_swing + 0.1)
    assert s.foot_right[2] == pytest.approx(-0.005)  # never deeper than search_depth


@pytest.mark.parametrize("when", ["dsp", "ssp"])
def test_safe_stop_ends_in_a_hold_over_the_middle_of_the_feet(plan, when):
    p = OnlinePattern(plan, WpgConfig())
    t_stop = 2.0 if when == "dsp" else plan.initial_hold + plan.initial_dsp + 0.5

    def land(k, t, side, prog):
        return (plan.steps[k].x, plan.steps[k].y, 0.0, plan.steps[k].yaw) if prog >= 1.0 - 1e-9 else None

    k = 0
    while k * DT < t_stop - 1e-9:
        t = k * DT
        side, prog = p.swing(t)
        if side is not None and prog >= 1.0 - 1e-9:
            p.touchdown(t, side, _feet(p, side, land(p.next_step, t, side, prog)))
        p.sample(t)
        k += 1
    p.stop(t_stop, _feet(p))
    samples = _walk(p, plan, land)
    assert p.stopped and p.duration < plan.duration
    steps_taken = 1 if when == "ssp" else 0
    assert p.next_step == steps_taken
    last = samples[-1]
    mid = 0.5 * (last.foot_right[:2] + last.foot_left[:2])
    np.testing.assert_allclose(last.zmp, mid, atol=1e-9)
    np.testing.assert_allclose(last.com, mid, atol=2e-3)
    assert np.abs(last.comd).max() < 1e-2
    assert any(e["event"] == "safe_stop" for e in p.events)


def test_touchdown_of_a_foot_that_is_not_swinging_is_refused(plan):
    p = OnlinePattern(plan, WpgConfig())
    p.sample(0.5)
    with pytest.raises(ValueError, match="no right swing now"):
        p.touchdown(0.5, "right", _feet(p))
    with pytest.raises(ValueError, match=r"side must be one of \('right', 'left'\), got 'R'"):
        p.touchdown(0.5, "R", _feet(p))


def test_wpg_config_validation():
    with pytest.raises(ValueError, match="wpg.search_speed"):
        WpgConfig(search_speed=0.0)
    with pytest.raises(ValueError, match="wpg.online"):
        WpgConfig(online="yes")
