"""walking_control.footsteps: the paper's plan, plan validation (sides, leg reach,
durations), file round trip and layouts."""

import json

import numpy as np
import pytest

from walking_control.footsteps import Footstep, FootstepPlan
from walking_control.reach import MAX_STEP


def test_paper_plan():
    p = FootstepPlan.paper()
    assert [s.side for s in p.steps] == ["right", "left", "right", "left"]
    np.testing.assert_allclose([s.x for s in p.steps], [0.2 / 3, 0.4 / 3, 0.2, 0.2], atol=1e-12)
    np.testing.assert_allclose([s.y for s in p.steps], [-0.085, 0.085, -0.085, 0.085], atol=1e-12)
    assert (p.ssp, p.dsp, p.com_height) == (1.0, 2.0, 0.78)
    assert p.initial_right == (0.0, -0.085, 0.0) and p.initial_left == (0.0, 0.085, 0.0)
    assert p.duration == pytest.approx(1 + 2 + 4 * 1 + 3 * 2 + 2 + 1)
    np.testing.assert_allclose(p.final_com(), [0.2, 0.0], atol=1e-12)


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
    (tmp_path / "a.toml").write_text("[plan]\nn_steps = 4\nstep_length = 0.0666666666666666667\n")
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
