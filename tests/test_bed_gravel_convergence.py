"""cosim.bed_gravel_convergence: the bed sole's sampling study on stone beds (the
check itself, at the default sampling, is tests/test_point_contact.py's)."""

import json

import numpy as np
import pytest

from cosim.bed_gravel_convergence import AIM, POSES, SITES, main, within_aim, worst, worst_rows


@pytest.fixture(scope="module")
def rows(sole_model):
    return worst_rows(sole_model, 1, subsamples=(1, 3), reference=12)


def test_rows_cover_every_pose_and_sampling(rows, sole_model):
    assert len(rows) == 2 * SITES * len(POSES)
    assert {r["pose"] for r in rows} == {p[0] for p in POSES}
    for r in rows:  # the finer sampling carries the nominal load where it is compared
        assert r["fine_fz_N"] == pytest.approx(sole_model.fz0, rel=1e-6)
        assert r["reference_n"] == 12
    # the half-patch shift moves the foot by half a cell in x and y
    lv = [r for r in rows if r["pose"] == "level" and r["n"] == 1]
    sh = [r for r in rows if r["pose"] == "shifted half a patch" and r["n"] == 1]
    for a, b in zip(lv, sh):
        np.testing.assert_allclose(np.subtract(b["xy_m"], a["xy_m"]), [0.224 / 24, 0.13 / 14], rtol=1e-9)


def test_finer_sampling_is_closer_to_the_reference(rows):
    """One point per patch misses the stones; 3 x 3 sees most of them."""
    w1, w3 = worst(rows, 1, "vs_reference"), worst(rows, 3, "vs_reference")
    assert w1["force_rel"] > 0.1 and w1["cop_m"] > 5e-3
    assert w3["force_rel"] < 0.5 * w1["force_rel"] and w3["cop_m"] < 0.5 * w1["cop_m"]
    assert not within_aim(w1)


def test_worst_is_the_largest_row(rows):
    for n in (1, 3):
        sel = [r["vs_fine"] for r in rows if r["n"] == n]
        assert worst(rows, n) == {k: max(d[k] for d in sel) for k in AIM}


def test_cli_writes_json_md_and_png(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(["--seeds", "0", "--subsamples", "1", "2", "--reference", "6", "--out", str(out), "--no-progress"]) == 0
    data = json.loads((out / "bed_gravel_convergence.json").read_text())
    assert data["command"].startswith("python -m cosim.bed_gravel_convergence --seeds 0")
    assert data["default"] == [5, 5]
    assert len(data["rows"]) == 2 * SITES * len(POSES)
    assert data["worst"]["1"]["vs_fine"] == worst(data["rows"], 1)
    md = (out / "bed_gravel_convergence.md").read_text()
    assert "## Against a sampling twice as fine" in md and "## Against a fine reference (6 x 6)" in md
    assert "1 x 1: worst force" in md and "**missed**" in md  # one point per patch misses the aim
    assert (out / "bed_gravel_convergence.png").stat().st_size > 10_000
    assert not list(out.glob("*.tmp*"))
    assert "Bed sole on gravel" in capsys.readouterr().out


@pytest.mark.parametrize(
    "args, message",
    [
        (["--subsamples", "0", "5"], "--subsamples needs integers >= 1, got 0 5"),
        (["--reference", "-1"], "--reference needs an integer >= 1 (or 0: none), got -1"),
        (["--seeds", "-2"], "seed must be an integer >= 0, got -2"),
        (["--resolution", "0.5"], "--resolution needs a grid in [1e-4, 0.01] m, got 0.5"),
    ],
)
def test_bad_options_exit_2_before_any_work(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as e:
        main([*args, "--out", str(tmp_path / "o")])
    assert e.value.code == 2
    err = capsys.readouterr()
    assert message in err.err and err.out == ""
    assert not (tmp_path / "o").exists()


def test_an_out_that_is_a_file_is_refused_before_any_work(refuses_out_file):
    refuses_out_file(main, "--seeds", "0")
