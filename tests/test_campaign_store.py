"""cosim.campaign.store: runs.parquet round trip, one row per run, atomic rewrites."""

from __future__ import annotations

import math

import pytest

from cosim.campaign.store import RunStore, read_rows, same_rows, to_table


def _row(i, **kw):
    return {
        "run_id": f"r{i}",
        "sample": i,
        "success": i % 2 == 0,
        "com_rms_error_m": 0.01 * i,
        "failure": "" if i % 2 == 0 else "fell",
        "n_ticks": 100 + i,
        "ffrf_patches": None,
        **kw,
    }


def test_round_trip_keeps_values_and_types(tmp_path):
    store = RunStore(tmp_path / "runs.parquet")
    rows = [
        _row(0, push_phase="ssp", payload=1.5),
        _row(1, push_phase=0.25, payload=2),
        _row(2, push_phase="dsp", payload=float("nan"), extra="only here"),
    ]
    for r in rows:
        store.add(r)
    back = read_rows(tmp_path / "runs.parquet")
    assert [r["run_id"] for r in back] == ["r0", "r1", "r2"]
    assert [r["push_phase"] for r in back] == ["ssp", 0.25, "dsp"]  # a mixed factor column comes back as it was
    assert back[1]["payload"] == 2.0 and math.isnan(back[2]["payload"])
    assert [type(r["n_ticks"]) for r in back] == [int] * 3 and back[1]["success"] is False
    assert back[0]["extra"] is None and back[2]["extra"] == "only here"
    t = to_table(rows)
    assert str(t.schema.field("n_ticks").type) == "int64" and str(t.schema.field("payload").type) == "double"


def test_one_row_per_run_and_no_temporary_files(tmp_path):
    path = tmp_path / "runs.parquet"
    store = RunStore(path)
    store.add(_row(0))
    store.add(_row(1))
    store.add(_row(0, failure="redone"))  # the same run again replaces its row
    assert len(store) == 2
    again = RunStore(path)
    assert again.run_ids() == ["r0", "r1"] and again.rows_by_id()["r0"]["failure"] == "redone"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs.parquet"]
    with pytest.raises(ValueError, match="a run row needs a run_id"):
        store.add({"sample": 3})


def test_duplicate_ids_in_a_file_keep_the_last(tmp_path):
    import pyarrow.parquet as pq

    path = tmp_path / "runs.parquet"
    pq.write_table(to_table([_row(0), _row(1), _row(0, failure="last")]), path)
    rows = read_rows(path)
    assert [r["run_id"] for r in rows] == ["r0", "r1"] and rows[0]["failure"] == "last"


def test_a_broken_file_is_a_clear_error(tmp_path):
    path = tmp_path / "runs.parquet"
    path.write_bytes(b"PAR1 not really")
    with pytest.raises(ValueError, match="runs.parquet is not a readable runs table"):
        RunStore(path)


def test_same_rows():
    a = [_row(0, wall=1.0), _row(1, x=float("nan"))]
    b = [_row(1, x=float("nan")), _row(0, wall=2.0)]
    assert same_rows(a, b, ignore=lambda c: c == "wall") == []
    assert same_rows(a, b) == ["r0 wall: 1.0 != 2.0"]
    assert same_rows(a, b[:1])[0].startswith("run ids differ")
