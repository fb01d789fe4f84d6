"""Tests of cosim.sole_compare: the per-foot force / CoP comparison of two runs."""

import json
import math

import numpy as np
import pytest

from cosim.logs import write_npz
from cosim.sole_compare import compare_logs, compare_runs


def _log(n=400, dfz=0.0, dcop=0.0, lift_right=(100, 200)):
    t = np.arange(n) * 0.005
    fz_r = np.full(n, 190.0) + dfz * np.sin(2 * np.pi * t)
    fz_l = np.full(n, 190.0)
    fz_r[lift_right[0] : lift_right[1]] = 0.0
    cop_r = np.zeros((n, 3))
    cop_r[:, 0] = 0.01 + dcop
    cop_r[lift_right[0] : lift_right[1]] = np.nan
    cop_l = np.zeros((n, 3))
    cop_l[:, 1] = 0.09 + dcop
    f = lambda fz: np.column_stack([np.zeros(n), np.zeros(n), fz])  # noqa: E731
    return {
        "truth.t": t,
        "truth.right.force": f(fz_r),
        "truth.left.force": f(fz_l),
        "truth.right.cop": cop_r,
        "truth.left.cop": cop_l,
    }


def test_rms_of_known_differences():
    a, b = _log(dfz=10.0, dcop=0.002), _log()
    c = compare_logs(a, b)
    r, l_ = c["feet"]["right"], c["feet"]["left"]
    # a sine of amplitude 10 N over whole periods (ticks 0..99 and 200..399 loaded,
    # 100..199 both zero): rms over all ticks = 10/sqrt(2) * sqrt(300/400)
    assert r["fz_rms_N"] == pytest.approx(10 / math.sqrt(2) * math.sqrt(0.75), rel=0.02)
    assert l_["fz_rms_N"] == 0.0
    # CoP compared only while loaded in both runs: a constant 2 mm offset
    assert r["cop_x_rms_m"] == pytest.approx(0.002, abs=1e-12)
    assert r["cop_y_rms_m"] == pytest.approx(0.0, abs=1e-12)
    assert r["loaded_ticks"] == 300 and l_["loaded_ticks"] == 400
    assert l_["cop_y_rms_m"] == pytest.approx(0.002, abs=1e-12)


def test_shorter_run_limits_the_window_and_identical_runs_agree():
    a, b = _log(n=400), _log(n=250)
    c = compare_logs(a, b)
    assert c["ticks"] == 250
    assert c["t_end_s"] == pytest.approx(249 * 0.005)
    assert all(d["fz_rms_N"] == 0.0 and d["cop_max_m"] == 0.0 for d in c["feet"].values())


def test_bad_inputs_are_clear_errors():
    a = _log()
    b = dict(a)
    b["truth.t"] = a["truth.t"] * 2  # another control period
    with pytest.raises(ValueError, match="not at the same times"):
        compare_logs(a, b)
    with pytest.raises(ValueError, match="lacks truth.left.cop"):
        compare_logs(a, {k: v for k, v in a.items() if k != "truth.left.cop"})
    with pytest.raises(ValueError, match="min_fz"):
        compare_logs(a, a, min_fz=float("nan"))


WALK_INPUTS = {
    "scenario": "paper_flat",
    "scenario_digest": "abc",
    "mode": "closed_loop",
    "seed": 0,
    "control_period_s": 0.005,
}


def _run_folder(d, log, sole, status="complete", **inputs):
    """A finished softsole walk folder: run.json (status), log.npz, summary.json."""
    from cosim.run_folder import RunFolder

    f = RunFolder.create(d, "walk", inputs={**WALK_INPUTS, "sole": sole, **inputs})
    write_npz(d / "log.npz", log)
    (d / "summary.json").write_text(json.dumps({"sole": sole, "success": True, "rtf": 1.0, "status": status}))
    if status != "running":
        f.finish(status)
    return d


def test_compare_finished_runs_writes_json_and_plot(tmp_path):
    for name, log in (("ffrf", _log(dfz=5.0)), ("bed", _log())):
        _run_folder(tmp_path / name, log, name)
    out = tmp_path / "cmp"
    c = compare_runs(runs=[tmp_path / "ffrf", tmp_path / "bed"], out_dir=out)
    assert c["labels"] == ["ffrf", "bed"]
    saved = json.loads((out / "compare.json").read_text())
    assert saved["feet"]["right"]["fz_rms_N"] == pytest.approx(c["feet"]["right"]["fz_rms_N"])
    assert (out / "compare_soles.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="does not exist"):
        compare_runs(runs=[tmp_path / "ffrf", tmp_path / "nope"], out_dir=out)


@pytest.mark.parametrize(
    "status, word", [("running", "incomplete"), ("interrupted", "interrupted"), ("error", "stopped by an error")]
)
def test_runs_must_be_complete(tmp_path, status, word):
    from cosim.cli import main

    a = _run_folder(tmp_path / "a", _log(), "ffrf")
    b = _run_folder(tmp_path / "b", _log(), "bed", status=status)
    out = tmp_path / "cmp"
    with pytest.raises(ValueError, match=f"--runs folder '{b}' is {word}"):
        compare_runs(runs=[a, b], out_dir=out)
    assert main(["compare-soles", "--runs", str(a), str(b), "--out", str(out)]) == 2
    assert not out.exists() or not (out / "compare.json").exists()


def test_runs_of_an_older_softsole_or_of_different_walks_are_refused(tmp_path, capsys):
    from cosim.cli import main

    a = _run_folder(tmp_path / "a", _log(), "ffrf")
    old = tmp_path / "old"  # a folder from before run.json: a summary says success, nothing says complete
    old.mkdir()
    write_npz(old / "log.npz", _log())
    (old / "summary.json").write_text(json.dumps({"sole": "bed", "success": True}))
    with pytest.raises(ValueError, match="has no run.json: .*older softsole: rerun it"):
        compare_runs(runs=[a, old], out_dir=tmp_path / "cmp")
    for key, value, word in (
        ("seed", 1, "seed"),
        ("mode", "open_loop", "mode"),
        ("scenario_digest", "other", "scenario contents"),
        ("control_period_s", 0.01, "control_period_s"),
    ):
        b = _run_folder(tmp_path / f"b_{key}", _log(), "bed", **{key: value})
        with pytest.raises(ValueError, match=f"differ in {word} .*allowed: two walks of the same scenario"):
            compare_runs(runs=[a, b], out_dir=tmp_path / "cmp")
        assert main(["compare-soles", "--runs", str(a), str(b), "--out", str(tmp_path / "cmp")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"differ in {word}" in err
    with pytest.raises(ValueError, match="is one of the --runs folders"):
        compare_runs(runs=[a, _run_folder(tmp_path / "b", _log(), "bed")], out_dir=a)


def test_a_comparison_folder_is_a_run_folder(tmp_path):
    from cosim.run_folder import read_manifest

    a, b = _run_folder(tmp_path / "a", _log(), "ffrf"), _run_folder(tmp_path / "b", _log(), "bed")
    compare_runs(runs=[a, b], out_dir=tmp_path / "cmp")
    m = read_manifest(tmp_path / "cmp")
    assert m["kind"] == "compare-soles" and m["status"] == "complete"
    assert set(m["files"]) == {"compare.json", "compare_soles.png"}
    with pytest.raises(ValueError, match="holds a compare-soles run"):
        compare_runs(runs=[a, b], out_dir=tmp_path / "cmp")
    compare_runs(runs=[a, b], out_dir=tmp_path / "cmp", overwrite=True)
