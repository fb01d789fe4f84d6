"""Touchdowns and anchors of a tick: the planned landing clock and the anchored observer."""

import numpy as np
import pytest

from sole_fem.model import SoleModel
from walking_control.config import controller_preset
from walking_control.controller import Controller
from walking_control.kinematic_plant import KinematicPlant
from walking_control.wpg import FootstepPlan


@pytest.fixture(scope="module")
def paper_controller():
    cfg, _ = controller_preset("paper")
    return Controller(FootstepPlan.paper(), SoleModel.default(), "closed_loop", cfg)


def test_planned_touchdowns_follow_the_plan_clock(paper_controller):
    tr = paper_controller.landings_tracker
    # the paper's plan: 1 s standing, 2 s DSP, then SSP 1 s / DSP 2 s per footstep
    assert [tr.planned_touchdown(k) for k in range(4)] == [4.0, 7.0, 10.0, 13.0]


def test_anchors_at_the_plan_put_the_soles_at_their_references(paper_controller):
    ctrl = paper_controller
    plant = KinematicPlant(ctrl.model, ctrl.sole)
    obs, ref, code = ctrl.landings_tracker.observe(plant.sensors(ctrl.q_command, 0.0), 0.0, False)
    assert code == 0 and ctrl.odometry is None
    np.testing.assert_allclose(obs.anchors, [ref.foot_right[:3], ref.foot_left[:3]], atol=0)
    # the blend of the two anchored feet puts each sole within the sole's compression of it
    np.testing.assert_allclose(obs.p_sole[:, :2], obs.anchors[:, :2], atol=1e-3)
