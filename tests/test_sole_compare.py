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
    fz_r[lift_right[0]:lift_right[1]] = 0.0
    cop_r = np.zeros((n, 3))
    cop_r[:, 0] = 0.01 + dcop
    cop_r[lift_right[0]:lift_right[1]] = np.nan
    cop_l = np.zeros((n, 3))
    cop_l[:, 1] = 0.09 + dcop
    f = lambda fz: np.column_stack([np.zeros(n), np.zeros(n), fz])  # noqa: E731
    return {"truth.t": t, "truth.right.force": f(fz_r), "truth.left.force": f(fz_l),
            "truth.right.cop": cop_r, "truth.left.cop": cop_l}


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


def test_compare_finished_runs_writes_json_and_plot(tmp_path):
    for name, log in (("ffrf", _log(dfz=5.0)), ("bed", _log())):
        d = tmp_path / name
        d.mkdir()
        write_npz(d / "log.npz", log)
        (d / "summary.json").write_text(json.dumps({"sole": name, "success": True, "rtf": 1.0}))
    out = tmp_path / "cmp"
    c = compare_runs(runs=[tmp_path / "ffrf", tmp_path / "bed"], out_dir=out)
    assert c["labels"] == ["ffrf", "bed"]
    saved = json.loads((out / "compare.json").read_text())
    assert saved["feet"]["right"]["fz_rms_N"] == pytest.approx(c["feet"]["right"]["fz_rms_N"])
    assert (out / "compare_soles.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="does not exist"):
        compare_runs(runs=[tmp_path / "ffrf", tmp_path / "nope"], out_dir=out)
