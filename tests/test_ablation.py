"""Ablation table: rows, paper comparison and files (from given run summaries)."""

from __future__ import annotations

import json

import pytest

from cosim.ablation import PAPER_OUTCOME, ablation_markdown, ablation_row, write_ablation


def _summary(scenario, terrain, mode, success, **kw):
    base = dict(
        scenario=scenario,
        terrain=terrain,
        mode=mode,
        sole="bed",
        seed=0,
        success=success,
        fell=not success,
        plan_completed=True,
        non_sole_contact=False,
        com_rms_error_m=0.012,
        zmp_rms_error_m=0.021,
        max_zmp_outside_support_m=0.0,
        final_com_error_m=0.01,
        observer_com_rms_error_m=0.02,
        min_pelvis_height_m=0.6,
        sim_time_s=15.0,
        wall_time_s=10.0,
        rtf=1.5,
        failure="" if success else "fell (pelvis 0.3 m < 0.5 m)",
        error="",
    )
    base.update(kw)
    return base


def test_rows_compare_with_the_paper(tmp_path):
    rows = [
        ablation_row(_summary("paper_flat", "flat", "closed_loop", True)),
        ablation_row(_summary("paper_flat", "flat", "rigid", True)),
        ablation_row(_summary("paper_gravel", "gravel", "open_loop", True)),
        ablation_row(_summary("paper_gravel", "gravel", "rigid", False, rtf=None)),
    ]
    assert [r["paper_success"] for r in rows] == [True, None, False, False]
    assert [r["agrees_with_paper"] for r in rows] == [True, None, False, True]
    md = ablation_markdown(rows)
    assert "Agreement with the paper: 2 of 3 reported outcomes." in md
    table = [line for line in md.splitlines() if line.startswith("| paper_")]
    assert len(table) == 4
    assert table[0].split("|")[5].strip() == "yes"
    assert table[0].split("|")[4].strip() == "—"  # no controller preset in this summary
    assert "| 15.00 | 1.2 | 2.1 | 1.0 | 2.0 | — | — | — | — | 1.50 |" in table[0]
    assert table[3].split("|")[-3].strip() == "—"  # missing RTF shown as a dash
    assert "fell (pelvis 0.3 m < 0.5 m)" in table[3]
    paths = write_ablation(rows, tmp_path)
    data = json.loads(paths["json"].read_text())
    assert [r["mode"] for r in data["rows"]] == ["closed_loop", "rigid", "open_loop", "rigid"]
    assert data["rows"][3]["rtf"] is None
    assert paths["md"].read_text() == md


def test_rigid_feet_are_scored_only_where_the_paper_reports_them():
    """With rigid feet the paper reports one outcome: rigid mode fails on gravel. A
    rigid-foot row of any other (terrain, mode) is not credited as agreeing."""
    rows = [
        ablation_row(_summary(sc, terrain, mode, ok, sole="rigid"))
        for sc, terrain in (("paper_flat", "flat"), ("paper_gravel", "gravel"))
        for mode, ok in (("closed_loop", True), ("open_loop", terrain == "flat"), ("rigid", False))
    ]
    assert [r["paper_success"] for r in rows] == [None, None, None, None, None, False]
    assert [r["agrees_with_paper"] for r in rows] == [None] * 5 + [True]
    assert "Agreement with the paper: 1 of 1 reported outcomes." in ablation_markdown(rows)


def test_paper_outcomes_table():
    # Closed loop walks everywhere; open loop only on flat; rigid fails on gravel.
    assert PAPER_OUTCOME[("gravel", "closed_loop")] and PAPER_OUTCOME[("flat", "closed_loop")]
    assert PAPER_OUTCOME[("flat", "open_loop")] and not PAPER_OUTCOME[("gravel", "open_loop")]
    assert PAPER_OUTCOME[("gravel", "rigid")] is False


def test_bad_mode_and_scenario(tmp_path):
    from cosim.ablation import run_ablation

    with pytest.raises(ValueError, match="mode 'fast' is unknown; allowed: closed_loop, open_loop, rigid"):
        run_ablation(tmp_path, modes=("fast",))
    with pytest.raises(ValueError, match="scenario 'moon' is unknown"):
        run_ablation(tmp_path, scenarios=("moon",))


def test_rows_say_which_controller_preset_ran():
    r = ablation_row(
        _summary(
            "paper_flat",
            "flat",
            "closed_loop",
            True,
            controller="paper",
            tilt_clamp_fraction_low_load=0.42,
            max_landing_error_m=0.021,
        )
    )
    line = [x for x in ablation_markdown([r]).splitlines() if x.startswith("| paper_")][0]
    assert line.split("|")[4].strip() == "paper"
    assert "| 2.1 |" in line and "| 42 % |" in line


def test_unknown_controller_preset(tmp_path):
    from cosim.ablation import run_ablation

    with pytest.raises(ValueError, match="controller 'fast' is unknown; allowed: default, paper"):
        run_ablation(tmp_path, controllers=("fast",))
