"""Run logs: files written, readable, atomic."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from cosim import logs


def _sample(n=7):
    rng = np.random.default_rng(1)
    ctrl = {
        "t": np.arange(n) * 0.005,
        "com_ref": rng.normal(size=(n, 2)),
        "phase": ["dsp"] * 3 + ["ssp"] * (n - 3),
    }
    truth = {
        "t": np.arange(n) * 0.005,
        "right.sole_R": rng.normal(size=(n, 3, 3)),
        "non_sole_contact": np.array([False] * (n - 1) + [True]),
    }
    return ctrl, truth


def test_npz_and_csv_round_trip(tmp_path):
    ctrl, truth = _sample()
    paths = logs.write_run_logs(
        tmp_path / "run", ctrl, truth, sensors={"q": np.ones((7, 34))}, summary={"success": True, "rtf": float("nan")}
    )
    data = logs.read_npz(paths["npz"])
    assert set(data) == {
        "ctrl.t",
        "ctrl.com_ref",
        "ctrl.phase",
        "truth.t",
        "truth.right.sole_R",
        "truth.non_sole_contact",
        "sensors.q",
    }
    np.testing.assert_array_equal(data["truth.right.sole_R"], truth["right.sole_R"])
    assert list(data["ctrl.phase"]) == ctrl["phase"]
    header, rows = logs.read_csv(paths["csv"])
    assert len(rows) == 7
    assert len(header) == 1 + 2 + 1 + 1 + 9 + 1 + 34
    assert "truth.right.sole_R[1,2]" in header
    col = header.index("truth.right.sole_R[1,2]")
    # Floats are written with full precision (repr round trip).
    assert [float(r[col]) for r in rows] == list(truth["right.sole_R"][:, 1, 2])
    assert [r[header.index("ctrl.phase")] for r in rows] == ctrl["phase"]
    assert [r[header.index("truth.non_sole_contact")] for r in rows] == ["0"] * 6 + ["1"]
    summary = json.loads(paths["summary"].read_text())
    assert summary == {"success": True, "rtf": None}


def test_mismatched_rows_are_reported(tmp_path):
    ctrl, truth = _sample()
    ctrl["extra"] = np.zeros(8)  # one row too many: truncated, and said so
    ctrl["short"] = np.zeros(3)  # too few: skipped, and said so
    paths = logs.write_run_logs(tmp_path, ctrl, truth, summary={})
    data = logs.read_npz(paths["npz"])
    assert data["ctrl.extra"].shape == (7,) and "ctrl.short" not in data
    notes = json.loads(paths["summary"].read_text())["log_notes"]
    assert any("ctrl.extra" in s for s in notes) and any("ctrl.short" in s for s in notes)
    with pytest.raises(ValueError, match=r"all have 3 rows \(one per tick\); these differ"):
        logs.write_npz(tmp_path / "x.npz", {"a": np.zeros(3), "b": np.zeros(4)})
    with pytest.raises(ValueError, match="is a scalar"):
        logs.write_csv(tmp_path / "x.csv", {"a": 1.0})


def test_atomic_write_leaves_old_file_on_failure(tmp_path):
    target = tmp_path / "summary.json"
    logs.write_json(target, {"v": 1})
    with pytest.raises(RuntimeError):
        with logs.atomic_write(target, "w") as fh:
            fh.write('{"v": 2, "half')
            raise RuntimeError("crash while writing")
    assert json.loads(target.read_text()) == {"v": 1}
    # No temporary file is left behind.
    assert os.listdir(tmp_path) == ["summary.json"]
    with pytest.raises(TypeError):
        logs.write_json(tmp_path / "bad.json", {"x": object()})
    assert sorted(os.listdir(tmp_path)) == ["summary.json"]


def test_stack_rows():
    rows = [{"a": 1.0, "b": [1, 2]}, {"a": 2.0, "b": [3, 4]}]
    s = logs.stack_rows(rows)
    assert s["a"].shape == (2,) and s["b"].tolist() == [[1, 2], [3, 4]]
    assert logs.stack_rows([]) == {}


def test_written_files_have_ordinary_permissions(tmp_path):
    path = logs.write_json(tmp_path / "s.json", {"a": 1})
    umask = os.umask(0)
    os.umask(umask)
    assert (path.stat().st_mode & 0o777) == (0o666 & ~umask)
