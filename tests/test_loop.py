"""End to end: the paper's plan on flat ground, closed loop, bed sole, co-simulated."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cosim.loop import run_scenario

MG = 39.0 * 9.81


@pytest.fixture(scope="module")
def flat_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper_flat")
    return run_scenario("paper_flat", mode="closed_loop", sole="bed", seed=0, out_dir=out, progress=False)


def test_paper_flat_closed_loop_succeeds(flat_run):
    m = flat_run.metrics
    assert flat_run.error == ""
    assert m.success, m.failure
    assert m.plan_completed and not m.fell and not m.non_sole_contact
    # measured (data/results/ablation_bed.md, default controller): final COM 0.4 cm, COM
    # RMS 0.3 cm, ZMP RMS 0.6 cm; the bounds are ~3x that (the paper's controller, whose
    # anchors are the planned footsteps, gives 1.4 / 1.0 / 1.1 cm and would fail them)
    assert m.final_com_error_m < 0.012
    assert m.min_pelvis_height_m > 0.5
    # Tracking: the true COM follows the WPG within millimetres, the ZMP stays in support.
    assert m.com_rms_error_m < 0.008
    assert m.zmp_rms_error_m < 0.015
    assert m.max_zmp_outside_support_m < 0.02
    assert m.sim_time_s == pytest.approx(flat_run.n_ticks * 0.005)
    assert m.rtf > 0


def test_run_log_is_consistent(flat_run):
    log = flat_run.log
    n = flat_run.n_ticks
    for key in ("truth.t", "truth.com", "sensors.q", "ctrl.com_ref", "ctrl.zmp_ref"):
        assert len(log[key]) == n, key
    # Tick k: sensors and ground truth at the same instant, 5 ms apart.
    np.testing.assert_allclose(log["sensors.t"], log["truth.t"])
    np.testing.assert_allclose(np.diff(log["truth.t"]), 0.005, atol=1e-9)
    # The robot is carried by its soles: total contact force ≈ M g on average.
    fz = log["truth.right.force"][:, 2] + log["truth.left.force"][:, 2]
    assert np.mean(fz) == pytest.approx(MG, rel=0.02)
    # It walked: the COM went forward by about the plan's 0.20 m.
    assert log["truth.com"][-1, 0] - log["truth.com"][0, 0] == pytest.approx(0.20, abs=0.05)


def test_outputs_written(flat_run, summary_keys):
    out = flat_run.out_dir
    names = {p.name for p in out.iterdir()}
    assert {
        "log.npz",
        "log.csv",
        "summary.json",
        "fig8_zmp_com_x.png",
        "fig8_zmp_com_y.png",
        "fig8_grf.png",
        "fig8_cop.png",
        "snapshots.png",
    } <= names
    summary = json.loads((out / "summary.json").read_text())
    for key in summary_keys:
        assert key in summary
    assert summary["success"] is True


def test_bad_run_arguments():
    with pytest.raises(ValueError, match="mode 'fast' is unknown; allowed: closed_loop, open_loop, rigid"):
        run_scenario("paper_flat", mode="fast")
    with pytest.raises(ValueError, match="sole 'jelly' is unknown; allowed: bed, rigid"):
        run_scenario("paper_flat", sole="jelly")
    with pytest.raises(ValueError, match="seed -1 is invalid"):
        run_scenario("paper_flat", seed=-1)
