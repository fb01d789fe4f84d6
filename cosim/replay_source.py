"""Where a replay's data come from (``cosim.replay``): a finished run folder or a
``RunResult``, and the run's scenario (to rebuild its terrain and sole model)."""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["load_run", "run_source", "scenario_of_run", "resolve_terrain"]


def load_run(run_dir) -> tuple[dict, dict]:
    """``(log, summary)`` of a finished run folder (``log.npz``, ``summary.json``)."""
    from cosim.logs import read_npz

    d = Path(run_dir)
    if not d.is_dir():
        raise ValueError(f"run folder {str(d)!r} does not exist (expected a folder written by softsole walk --out DIR)")
    for name in ("log.npz", "summary.json"):
        if not (d / name).is_file():
            raise ValueError(f"run folder {str(d)!r} has no {name} (a finished run writes log.npz and summary.json)")
    try:
        summary = json.loads((d / "summary.json").read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{d / 'summary.json'} is not valid JSON: {exc}") from None
    return read_npz(d / "log.npz"), summary


def run_source(source) -> tuple[dict, dict]:
    """``(log, summary)`` of a run folder or a ``cosim.run_result.RunResult``."""
    from cosim.run_result import RunResult

    if isinstance(source, RunResult):
        return dict(source.log), source.summary()
    if isinstance(source, (str, Path)):
        return load_run(source)
    raise ValueError(f"source must be a run folder or a RunResult, got {type(source).__name__}")


def scenario_of_run(summary: dict):
    """The run's scenario, loaded again (None if it cannot be)."""
    from cosim.scenario import load_scenario

    name = summary.get("scenario")
    try:
        return load_scenario(name) if name else None
    except (ValueError, OSError):
        return None


def resolve_terrain(summary: dict, terrain):
    """``terrain``, or the run's scenario's terrain rebuilt."""
    if terrain is not None:
        return terrain
    sc = scenario_of_run(summary)
    if sc is None:
        raise ValueError(
            f"terrain: the run's scenario {summary.get('scenario')!r} cannot be "
            "loaded to rebuild its terrain; pass terrain= (a sole_fem.ground object)"
        )
    return sc.build_terrain()
