"""Leg odometry: contact hysteresis, touchdown gating, anchors; and on the kinematic
plant, a foot that lands 2 cm off its plan is anchored where it is and the walk returns
to its plan at the next footsteps."""

import numpy as np
import pytest

from sole_fem.model import SoleModel
from walking_control.config import controller_preset
from walking_control.controller import Controller
from walking_control.kinematic_plant import KinematicPlant
from walking_control.odometry import Landing, LegOdometry, OdometryConfig
from walking_control.wpg import FootstepPlan


def test_contact_hysteresis_and_touchdown_window():
    odo = LegOdometry(OdometryConfig(fz_on=25.0, fz_off=10.0, touchdown_window=0.5), (0, -0.085, 0), (0, 0.085, 0))
    assert odo.contact(380.0, 0.0) == (True, False)  # starts in contact, left drops below 10 N
    assert odo.contact(380.0, 20.0) == (True, False)  # 20 N < fz_on: not back yet
    assert odo.contact(380.0, 26.0) == (True, True)
    assert odo.contact(380.0, 12.0) == (True, True)  # hysteresis: still on above fz_off
    assert odo.contact(380.0, float("nan")) == (True, True)  # a bad reading changes nothing
    assert odo.touchdown("left", "left", 0.6)
    assert not odo.touchdown("left", "left", 0.3)  # a bump early in the swing
    assert not odo.touchdown("left", "right", 0.9)  # not the swing foot
    assert not odo.touchdown("left", None, None)  # double support
    # an infinite force is no reading either; the right foot leaves below fz_off, is back from fz_on
    assert odo.contact(float("-inf"), 5.0) == (True, False)
    assert odo.contact(9.0, float("inf")) == (False, False)
    assert odo.contact(25.0, 24.0) == (True, False)


def test_anchors_start_at_the_plan_and_hold_what_is_set():
    odo = LegOdometry(OdometryConfig(), (0.0, -0.085, 0.1), (0.0, 0.085, -0.1))
    assert odo.anchor("right") == (0.0, -0.085, 0.0, 0.1)
    odo.set_anchor("right", (0.07, -0.09, 0.004, 0.02))
    assert odo.anchors[0] == (0.07, -0.09, 0.004) and odo.anchor("left")[3] == -0.1
    points = odo.anchor_points
    assert [p.tolist() for p in points] == [list(a) for a in odo.anchors]
    assert points[0].dtype == np.float64 and not points[0].flags.writeable
    odo.set_anchor("right", (0.1, -0.08, 0.0, 0.0))
    assert points[0].tolist() == [0.07, -0.09, 0.004]  # the arrays handed out do not change
    assert odo.anchor_points[0].tolist() == [0.1, -0.08, 0.0]
    with pytest.raises(ValueError, match="anchor"):
        odo.set_anchor("left", (0.0, float("nan"), 0.0, 0.0))
    ld = Landing("right", 4.0, 0, (0.07, -0.09, 0.0, 0.02), (0.0667, -0.085, 0.0), "early", -0.05)
    assert ld.error_xy == pytest.approx(np.hypot(0.0033, 0.005), rel=1e-3)
    assert ld.to_dict()["error_yaw_rad"] == pytest.approx(0.02)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"fz_on": 5.0, "fz_off": 10.0}, "hysteresis"),
        ({"fz_on": -1.0}, "fz_on"),
        ({"touchdown_window": 1.0}, "touchdown_window"),
        ({"anchors": "gps"}, "anchors"),
        ({"swing_target": "stance"}, "swing_target"),
    ],
)
def test_bad_odometry_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        OdometryConfig(**kwargs)


def _walk_with_a_landing_error(preset, offset=(0.0, -0.02)):
    """The paper plan on the kinematic plant; the right foot's first step lands 2 cm out."""
    sole = SoleModel.default()
    cfg, _ = controller_preset(preset)
    plan = FootstepPlan.paper()
    c = Controller(plan, sole, "closed_loop", cfg)
    # the initial stance is each foot's first touchdown: the right foot's first step is its 2nd
    plant = KinematicPlant(c.model, sole, landing_offsets={("r", 2): offset})
    k, truth = 0, []
    while k * c.dt <= c.duration + 1e-9:
        t = k * c.dt
        s = plant.sensors(c.q_command, t)
        truth.append((plant.com.copy(), plant.contact["r"]))
        c.step(s, t)
        k += 1
    landings = {}
    for foot, t, x, y in plant.landings:
        landings.setdefault(foot, []).append((t, x, y))
    return c, plant, plan, landings


@pytest.fixture(scope="module")
def pushed():
    return _walk_with_a_landing_error("default")


def test_the_anchor_follows_a_foot_that_landed_off(pushed):
    c, plant, plan, landings = pushed
    t_land, x, y = landings["r"][1]
    assert y == pytest.approx(plan.steps[0].y - 0.02, abs=5e-4)  # the plant did push it
    L = c.log
    after = (L["t"] > t_land + 0.2) & (L["t"] < t_land + 2.0)  # while it stands there
    anchor = L["anchor_right"][after, :2]
    assert np.abs(anchor - [x, y]).max() < 2e-3
    meas = c.landings[0]
    assert meas.side == "right" and meas.step == 0
    assert np.hypot(meas.measured[0] - x, meas.measured[1] - y) < 2e-3


def test_the_next_footsteps_land_back_on_the_plan(pushed):
    c, plant, plan, landings = pushed
    t, x, y = landings["l"][1]  # the next footstep (left, step 2 of the plan)
    assert np.hypot(x - plan.steps[1].x, y - plan.steps[1].y) < 5e-3
    t, x, y = landings["r"][2]  # and the pushed foot's next footstep
    assert np.hypot(x - plan.steps[2].x, y - plan.steps[2].y) < 5e-3
    assert np.linalg.norm(plant.com[:2] - c.final_com_ref[:2]) < 5e-3


def test_anchoring_at_the_plan_does_not_see_the_landing_error():
    """The paper's observer anchors the pushed foot at its plan: 2 cm wrong while it stands."""
    c, plant, plan, landings = _walk_with_a_landing_error("paper")
    t_land, x, y = landings["r"][1]
    L = c.log
    after = (L["t"] > t_land + 0.2) & (L["t"] < t_land + 2.0)
    assert np.abs(L["anchor_right"][after, 1] - y).min() > 0.015
