"""End to end, co-simulated: the default stabilizer (leg odometry, online pattern, robust
admittance) on stone beds it was never run on, its admittance clamp statistics on the
paper's plan against the paper's controller, and walks with injected sensor faults."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cosim.faults import Fault
from cosim.loop import run_scenario
from cosim.scenario import load_scenario


def _bed(name: str, terrain_seed: int, **run):
    """A shipped scenario on another stone bed (its [terrain] seed replaced)."""
    sc = load_scenario(name)
    sc = dataclasses.replace(sc, terrain={**sc.terrain, "seed": terrain_seed}, **run)
    assert sc.terrain["seed"] != load_scenario(name).terrain["seed"]
    return sc


@pytest.fixture(scope="module")
def eight_steps():
    return run_scenario(_bed("gravel_8_steps", 42), progress=False, plots=False)


@pytest.fixture(scope="module")
def paper_gravel():
    return run_scenario(_bed("paper_gravel", 2026), progress=False, plots=False)


@pytest.fixture(scope="module")
def paper_flat_paper_preset():
    return run_scenario("paper_flat", controller="paper", progress=False, plots=False)


@pytest.mark.parametrize("run", ["eight_steps", "paper_gravel"])
def test_walks_on_unseen_stone_beds_and_knows_where_it_is(run, request):
    r = request.getfixturevalue(run)
    m = r.metrics
    assert r.error == "" and m.success, m.failure
    assert m.final_com_error_m < 0.03
    assert m.observer_com_rms_error_m < 0.01
    # the feet land where planned, in the world: the walk does not drift
    assert m.max_landing_error_m < 0.02 and m.final_feet_drift_m < 0.02
    assert m.anchor_rms_error_m < 0.01
    assert m.final_mode == "nominal" and m.fallback_events == 0
    n = len(load_scenario("gravel_8_steps" if run == "eight_steps" else "paper_gravel").build_plan().steps)
    assert len(r.info["landings"]) == n and all(e is not None for e in m.landing_errors_m)


def test_admittance_clamp_rarely_binds_with_the_default_and_often_with_the_papers(
    paper_gravel, paper_flat_paper_preset
):
    m = paper_gravel.metrics
    assert m.tilt_clamp_fraction < 0.03 and m.tilt_clamp_fraction_low_load < 0.10
    p = paper_flat_paper_preset.metrics
    assert p.success  # the paper's controller walks on flat ground ...
    assert p.tilt_clamp_fraction_low_load > 0.2  # ... with its CoP loop on the rate clamp


def test_tp_estimate_is_reported_and_plausible(paper_gravel):
    m = paper_gravel.metrics
    assert 0.03 < m.tp_estimate_s < 0.5 and m.tp_estimate_iqr_s >= 0


FAULTS = {
    "ft_dropout": Fault("ft_dropout", 3.5, 0.05, "left"),  # single support on the left foot
    "imu_glitch": Fault("imu_glitch", 5.0, 0.02, "", 0.2),
    "encoder_stuck": Fault("encoder_stuck", 6.0, math.inf, "R_KNEE_P"),
}


@pytest.mark.parametrize("kind", sorted(FAULTS))
def test_sensor_faults_end_in_a_walk_or_a_safe_stop_never_a_nan(kind):
    r = run_scenario("paper_flat", faults=[FAULTS[kind]], progress=False, plots=False)
    m = r.metrics
    assert r.error == "" and not m.fell and not m.non_sole_contact
    q = r.log["ctrl.q_cmd"]
    assert np.all(np.isfinite(q))
    flags = r.log["ctrl.sensor_flags"]
    assert np.any(flags != 0)  # the guard saw the fault
    if kind == "encoder_stuck":
        assert r.info["safe_stop"] and m.final_mode == "safe_stop"
        assert any(e.get("event") == "safe_stop" for e in r.info["events"])
        assert m.final_com_error_feet_m < 0.03  # it stopped standing over its feet
    else:
        assert m.success, m.failure
