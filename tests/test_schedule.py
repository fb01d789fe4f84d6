"""The phase schedule of a plan, and which foot stands at a sample."""

import numpy as np
import pytest

from walking_control.footsteps import FootstepPlan
from walking_control.schedule import build_schedule, stance_at


def test_paper_schedule_and_stance():
    plan = FootstepPlan.paper()
    feet = {"right": plan.initial_right, "left": plan.initial_left}
    segs, final = build_schedule(plan, 0.0, feet, plan.steps)
    # initial hold, initial DSP, 4 x SSP, 3 x DSP between them, final DSP, final hold
    assert [s.phase for s in segs] == ["dsp", "dsp"] + ["ssp", "dsp"] * 3 + ["ssp", "dsp", "dsp"]
    assert segs[-1].t1 == pytest.approx(plan.duration) and final["left"] == plan.steps[-1].pose
    for a, b in zip(segs, segs[1:]):
        assert a.t1 == pytest.approx(b.t0)
    ssp = segs[2]
    assert ssp.swing == "right" and stance_at(ssp, ssp.zmp_from, np.zeros(4), np.zeros(4)) == "left"
    hold = segs[0]  # both feet equally far from the ZMP: the segment's own stance foot
    pR = np.array([*plan.initial_right[:2], 0.0, 0.0])
    pL = np.array([*plan.initial_left[:2], 0.0, 0.0])
    assert stance_at(hold, hold.zmp_from, pR, pL) == hold.stance == "left"
    assert stance_at(hold, pR[:2] + [0.0, 0.01], pR, pL) == "right"
