"""A campaign's table of runs: ``runs.parquet`` (pyarrow), one row per run.

:class:`RunStore` keeps the rows in memory and rewrites the whole file atomically
(a temporary file in the same folder, then ``os.replace``) after every added row:
a reader — or a campaign killed at any instant — sees the table as it was after
some row, never a half-written file. Rows are keyed by ``run_id``: adding a row
whose id is already there replaces it (one row per run, whatever happens), and a
table read back with repeated ids (written by something else) keeps the last.

Column types are inferred over all rows: booleans, integers (int64), numbers
(float64; NaN kept), text; a column mixing kinds (e.g. ``push_phase`` with levels
``0.25`` and ``"ssp"``) is stored as text, and the factor columns are read back
as the values they were (``cosim.campaign.factors.parse_value``).
"""

from __future__ import annotations

import json
import math
import numbers
from pathlib import Path

from cosim.campaign import factors as fx


def _kind(values) -> str:
    vals = [v for v in values if v is not None]
    if not vals:
        return "null"
    if all(isinstance(v, bool) for v in vals):
        return "bool"
    if all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in vals):
        return "int"
    if all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in vals):
        return "float"
    if all(isinstance(v, str) for v in vals):
        return "str"
    return "mixed"


def _text(v) -> str | None:
    if v is None:
        return None
    if isinstance(v, str):
        return v
    if isinstance(v, float):
        return repr(v)
    return json.dumps(v, default=str) if isinstance(v, (list, dict)) else str(v)


def to_table(rows: list[dict]):
    """The rows as a ``pyarrow.Table`` (columns in first-seen order, types inferred)."""
    import pyarrow as pa

    columns: list[str] = []
    seen = set()
    for r in rows:
        for k in r:
            if k not in seen:
                seen.add(k)
                columns.append(k)
    arrays, names = [], []
    for c in columns:
        vals = [r.get(c) for r in rows]
        kind = _kind(vals)
        if kind == "bool":
            arr = pa.array(vals, pa.bool_())
        elif kind == "int":
            arr = pa.array([None if v is None else int(v) for v in vals], pa.int64())
        elif kind == "float":
            arr = pa.array([None if v is None else float(v) for v in vals], pa.float64())
        elif kind == "null":
            arr = pa.array(vals, pa.null())
        else:
            arr = pa.array([_text(v) for v in vals], pa.string())
        arrays.append(arr)
        names.append(c)
    return pa.table(arrays, names=names)


def _restore(row: dict) -> dict:
    """Factor values stored as text (a mixed column) back to what they were."""
    for name in fx.NAMES:
        v = row.get(name)
        if isinstance(v, str):
            try:
                row[name] = fx.parse_value(name, v)
            except ValueError:
                pass
    return row


def read_rows(path) -> list[dict]:
    """The rows of a ``runs.parquet`` (one per run id, the last one kept)."""
    import pyarrow.parquet as pq

    rows = [_restore(r) for r in pq.read_table(path).to_pylist()]
    by_id = {}
    for r in rows:
        by_id[r.get("run_id")] = r
    return list(by_id.values())


class RunStore:
    """The rows of ``path`` (``runs.parquet``); :meth:`add` stores one more, atomically."""

    def __init__(self, path):
        self.path = Path(path)
        self._rows: dict = {}
        if self.path.exists():
            try:
                rows = read_rows(self.path)
            except Exception as exc:  # pyarrow raises several kinds for a bad file
                raise ValueError(
                    f"{self.path} is not a readable runs table ({type(exc).__name__}: "
                    f"{exc}); move it away to start the campaign afresh"
                ) from None
            self._rows = {r["run_id"]: r for r in rows}

    def run_ids(self) -> list[str]:
        return list(self._rows)

    def rows_by_id(self) -> dict:
        return dict(self._rows)

    def __len__(self) -> int:
        return len(self._rows)

    def add(self, row: dict) -> None:
        """Store ``row`` (replacing a row of the same run id) and rewrite the file."""
        if not row.get("run_id"):
            raise ValueError("a run row needs a run_id")
        self._rows[row["run_id"]] = row
        self.write()

    def write(self) -> Path:
        import pyarrow.parquet as pq

        from sole_fem.atomic import atomic_path

        with atomic_path(self.path) as tmp:
            pq.write_table(to_table(list(self._rows.values())), tmp)
        return self.path


def same_rows(a: list[dict], b: list[dict], ignore=lambda c: False) -> list[str]:
    """Differences between two lists of rows matched by run id (columns for which
    ``ignore(column)`` is true are skipped; NaN equals NaN); [] if none."""
    diffs = []
    ia = {r["run_id"]: r for r in a}
    ib = {r["run_id"]: r for r in b}
    if set(ia) != set(ib):
        diffs.append(f"run ids differ: {sorted(set(ia) ^ set(ib))[:5]}")
    for rid in sorted(set(ia) & set(ib)):
        ra, rb = ia[rid], ib[rid]
        for c in sorted(set(ra) | set(rb)):
            if ignore(c):
                continue
            va, vb = ra.get(c), rb.get(c)
            if isinstance(va, float) and isinstance(vb, float) and math.isnan(va) and math.isnan(vb):
                continue
            if va != vb or type(va) is not type(vb):
                diffs.append(f"{rid} {c}: {va!r} != {vb!r}")
    return diffs
