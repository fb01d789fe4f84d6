"""The FEM-on-gravel mesh study: its quantities and files (coarse meshes)."""

import json

import pytest

from sole_fem.gravel_convergence import RATIOS, main, study_mesh


def test_study_quantities_on_a_coarse_mesh():
    res = study_mesh((8, 5, 2), ratios=(0.5, 1.0, 2.0))
    rows = res["rows"]
    assert [r["fz_over_fz0"] for r in rows] == [0.5, 1.0, 2.0]
    # more load: more compression, more contact, stiffer in rotation (the contact grows)
    for a, b in zip(rows, rows[1:]):
        assert b["compression_m"] > a["compression_m"] > 0
        assert b["contact_area_fraction"] >= a["contact_area_fraction"]
        assert b["torque_stiffness_y"] > a["torque_stiffness_y"]
    # softer than flat ground in rotation at F_z0
    assert res["flat_torque_stiffness_y"] > 1.5 * rows[1]["torque_stiffness_y"]
    assert all(0 < r["contact_area_fraction"] < 1 for r in rows)


def test_main_writes_the_files(tmp_path):
    assert main(["--out", str(tmp_path), "--meshes", "6,4,2"]) == 0
    data = json.loads((tmp_path / "gravel_convergence.json").read_text())
    assert data["command"].endswith("--meshes 6,4,2")
    assert [r["fz_over_fz0"] for r in data["results"][0]["rows"]] == list(RATIOS)
    md = (tmp_path / "gravel_convergence.md").read_text()
    assert "Made by `python -m sole_fem.gravel_convergence" in md and "| 6x4x2 |" in md
    assert (tmp_path / "gravel_convergence.png").stat().st_size > 1000
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path), "--meshes", "6,4"])


# ------------------------------------------------------------------ adaptive study
@pytest.mark.parametrize(
    "argv",
    [
        ["--adaptive", "6,4", "1"],
        ["--adaptive", "6,4,2", "-1"],
        ["--adaptive", "6,4,2", "x"],
        ["--adaptive", "6,4,2", "1", "--ratios", "0"],
        ["--seed", "1"],
    ],
)
def test_main_adaptive_rejects_bad_input(tmp_path, argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(["--out", str(tmp_path), *argv])
    assert e.value.code == 2
    assert "error:" in capsys.readouterr().err


@pytest.mark.parametrize("extra", [["--meshes", "8,5,2"], ["--adaptive", "8,5,2", "1"]])
def test_an_out_that_is_a_file_is_refused_before_any_solve(refuses_out_file, extra):
    from sole_fem.gravel_convergence import main

    refuses_out_file(main, *extra)


def test_a_negative_bed_seed_is_a_usage_error(capsys):
    from sole_fem.gravel_convergence import main

    with pytest.raises(SystemExit) as e:
        main(["--out", "unused", "--adaptive", "8,5,2", "0", "--seed", "-1"])
    assert e.value.code == 2 and "seed must be an integer >= 0, got -1" in capsys.readouterr().err
