"""Run logs: every signal of a walk as ``log.npz`` and ``log.csv``, plus ``summary.json``.

A run log is a flat dict ``name -> array`` with one row per controller tick
(5 ms). Names are prefixed by their source:

- ``ctrl.<key>``: the controller's own log (``Controller.log``: references,
  commands, estimates, per-block timings);
- ``truth.<key>``: the simulator's ground truth (never seen by the controller);
- ``sensors.<key>``: the readings the controller received (``SensorReadings``).

Arrays are (T,) or (T, ...); in the CSV, an array of shape (T, a, b) becomes the
columns ``name[0,0] ... name[a-1,b-1]`` (row-major), strings stay text, booleans
become 0/1. The npz keeps the original shapes (load with ``read_npz``).

All files are written atomically (``sole_fem.atomic``): to a temporary file in the
same folder, flushed to disk, then ``os.replace`` — a reader never sees a half-written
file.

Public API: ``atomic_write``, ``write_npz``, ``read_npz``, ``write_csv``,
``read_csv``, ``write_json``, ``write_run_logs``, ``stack_rows``.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from sole_fem.atomic import atomic_open as atomic_write  # the one atomic writer (fsync'd)


def _as_array(name: str, value) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype == object:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            arr = np.asarray([str(v) for v in value])
    if arr.ndim == 0:
        raise ValueError(f"log signal {name!r} is a scalar; every signal needs one row per tick")
    return arr


def _check_rows(arrays: dict) -> int:
    rows = {name: len(a) for name, a in arrays.items()}
    if not rows:
        raise ValueError("the log is empty: nothing to write")
    n = next(iter(rows.values()))
    bad = {k: v for k, v in rows.items() if v != n}
    if bad:
        raise ValueError(f"log signals must all have {n} rows (one per tick); these differ: {bad}")
    return n


def write_npz(path, arrays: dict) -> Path:
    """Write ``arrays`` (name -> array) to a compressed npz, atomically."""
    arrays = {k: _as_array(k, v) for k, v in arrays.items()}
    _check_rows(arrays)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    with atomic_write(path, "wb") as fh:
        fh.write(buf.getvalue())
    return Path(path)


def read_npz(path) -> dict:
    """Read a log npz back into a dict of arrays (no pickles)."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def _columns(name: str, arr: np.ndarray):
    if arr.ndim == 1:
        return [name], arr.reshape(-1, 1)
    flat = arr.reshape(arr.shape[0], -1)
    idx = np.ndindex(*arr.shape[1:])
    return [f"{name}[{','.join(map(str, i))}]" for i in idx], flat


def write_csv(path, arrays: dict) -> Path:
    """Write ``arrays`` as one wide CSV (header row, one row per tick), atomically."""
    arrays = {k: _as_array(k, v) for k, v in arrays.items()}
    n = _check_rows(arrays)
    header, blocks = [], []
    for name, arr in arrays.items():
        cols, flat = _columns(name, arr)
        header += cols
        if flat.dtype.kind == "b":
            flat = flat.astype(int)
        # csv writes Python floats with repr: the shortest text that round-trips.
        blocks.append((flat.astype(np.float64) if flat.dtype.kind == "f" else flat.astype(str)).tolist())
    with atomic_write(path, "w") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows([sum((b[i] for b in blocks), []) for i in range(n)])
    return Path(path)


def read_csv(path) -> tuple[list[str], list[list[str]]]:
    """Read a CSV log: (header, rows of strings)."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot write {type(obj).__name__} to JSON")


def _clean_json(obj):
    """Replace non-finite floats by None (JSON has no NaN/inf)."""
    if isinstance(obj, dict):
        return {k: _clean_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean_json(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean_json(obj.tolist())
    if isinstance(obj, (float, np.floating)) and not np.isfinite(obj):
        return None
    return obj


def write_json(path, obj) -> Path:
    """Write ``obj`` as indented JSON (NaN → null), atomically."""
    text = json.dumps(_clean_json(obj), indent=2, default=_json_default, allow_nan=False)
    with atomic_write(path, "w") as fh:
        fh.write(text + "\n")
    return Path(path)


def stack_rows(rows: list[dict]) -> dict:
    """Turn a list of per-tick dicts into a dict of stacked arrays: the keys every row
    has, except those whose values do not stack (ragged, e.g. a list of names that
    changes length from tick to tick: not a per-tick array signal)."""
    if not rows:
        return {}
    out = {}
    for k in (k for k in rows[0] if all(k in r for r in rows)):
        try:
            out[k] = np.asarray([r[k] for r in rows])
        except ValueError:
            continue
    return out


def write_run_logs(out_dir, ctrl: dict, truth: dict, sensors: dict | None = None, summary: dict | None = None) -> dict:
    """Write ``log.npz``, ``log.csv`` (and ``summary.json``) into ``out_dir``.

    Controller signals whose length differs from the ground truth's (e.g. a log
    with one extra final row) are truncated to the common number of ticks, and
    this is recorded in the summary under ``log_notes``.
    Returns {"npz": path, "csv": path, "summary": path or None}.
    """
    out = Path(out_dir)
    arrays, notes = {}, []
    n = None
    for prefix, src in (("truth", truth), ("ctrl", ctrl), ("sensors", sensors or {})):
        for k, v in src.items():
            a = _as_array(f"{prefix}.{k}", v)
            if n is None:
                n = len(a)
            if len(a) != n:
                notes.append(f"{prefix}.{k}: {len(a)} rows, truncated/skipped to {n}")
                if len(a) < n:
                    continue
                a = a[:n]
            arrays[f"{prefix}.{k}"] = a
    paths = {
        "npz": write_npz(out / "log.npz", arrays),
        "csv": write_csv(out / "log.csv", arrays),
        "summary": None,
    }
    if summary is not None:
        summary = dict(summary)
        if notes:
            summary["log_notes"] = notes
        paths["summary"] = write_json(out / "summary.json", summary)
    return paths
