"""cosim.ffrf_sole.gravel_convergence: on a stone bed, the flexible sole's contact at
the default sampling is converged (within 2 % / 1 mm of a sampling twice as fine),
where one point per patch misses most of the stones."""

import numpy as np
import pytest

from cosim.ffrf_sole.gravel_convergence import LOAD, POSES, differences, study


@pytest.fixture(scope="module")
def rows(ffrf_cfg, ffrf_modes):
    poses = [p for p in POSES if p[0] in ("level", "pitch 20 mrad", "shifted half a patch")]
    return study(seeds=(0,), poses=poses, cfg=ffrf_cfg, modes=ffrf_modes)


def test_default_sampling_is_converged(rows):
    assert [r["pose"] for r in rows] == ["level", "pitch 20 mrad", "shifted half a patch"]
    for r in rows:
        d = differences(r)
        assert d["force_rel"] < 0.02, r["pose"]
        assert d["cop_m"] < 1e-3, r["pose"]
        assert d["moment_rel"] < 0.02, r["pose"]
        for w in r["wrench"].values():  # both carry the nominal load on part of the patches
            assert w["force"][2] == pytest.approx(LOAD, rel=1e-5)
            assert 10 < w["active"] < 84


def test_one_point_per_patch_misses_the_stones(rows):
    """At the same pose the patch centres alone carry a small part of the load: the
    stones between them were invisible to the old contact."""
    for r in rows:
        assert r["point_contact_fz_N"] < 0.5 * LOAD, r["pose"]


def test_tilt_moves_the_centre_of_pressure(rows):
    level, pitch = rows[0]["wrench"][rows[0]["default"]], rows[1]["wrench"][rows[1]["default"]]
    # toe down (pitch > 0 about y): the load moves forward onto the front stones
    assert np.array(pitch["cop"])[0] > np.array(level["cop"])[0] + 0.02


def test_bad_subsamples_exit_2_before_any_solve(capsys):
    from cosim.ffrf_sole.gravel_convergence import main

    with pytest.raises(SystemExit) as e:
        main(["--subsamples", "0", "4", "--seeds", "0"])
    assert e.value.code == 2
    assert "--subsamples needs two integers >= 1, got 0 4" in capsys.readouterr().err


def test_a_pose_that_did_not_converge_is_a_row_left_out_of_the_worst_case(rows, tmp_path):
    import json

    from cosim.ffrf_sole.gravel_convergence import solved, write_results

    failed = {"seed": 7, "pose": "roll 20 mrad", "default": rows[0]["default"], "fine": rows[0]["fine"]}
    failed["failed"] = "the static contact solve did not converge"
    table = [*rows, failed]
    js, md = write_results(table, tmp_path, "cmd")
    assert solved(table) == rows
    text = md.read_text()
    assert "| 7 | roll 20 mrad | static solve did not converge: the static contact solve did not converge |" in text
    worst_force = max(differences(r)["force_rel"] for r in rows)
    assert f"Worst over the table ({len(rows)} of {len(table)} poses solved): force {100 * worst_force:.2f} %" in text
    assert json.loads(js.read_text())["differences"][-1] is None
    with pytest.raises(RuntimeError, match="no pose of the study converged"):
        write_results([failed], tmp_path / "none", "cmd")
    assert not (tmp_path / "none").exists()  # nothing written


def test_an_out_that_is_a_file_is_refused_before_any_solve(refuses_out_file):
    from cosim.ffrf_sole.gravel_convergence import main

    refuses_out_file(main, "--seeds", "0")


def test_a_negative_bed_seed_is_a_usage_error(capsys):
    from cosim.ffrf_sole.gravel_convergence import main

    with pytest.raises(SystemExit) as e:
        main(["--out", "unused", "--seeds", "0", "-1"])
    assert e.value.code == 2 and "seed must be an integer >= 0, got -1" in capsys.readouterr().err
