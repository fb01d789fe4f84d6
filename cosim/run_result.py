"""The outcome of one co-simulated walk (``RunResult``), the rows its log is stacked
from, and writing it to a run folder (``write_outputs``). ``cosim.loop`` runs the walk
and re-exports these names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim import metrics as metrics_mod

__all__ = ["RunResult", "truth_row", "sensor_row", "write_outputs"]


@dataclass
class RunResult:
    """Outcome of one co-simulated walk."""

    scenario: str
    mode: str
    sole: str
    seed: int
    metrics: metrics_mod.Metrics
    log: dict = field(repr=False)
    error: str = ""
    n_ticks: int = 0
    out_dir: Path | None = None
    files: list = field(default_factory=list)
    info: dict = field(default_factory=dict)
    #: "complete" (ran to the plan's end, the fall or max_time), "interrupted" (``stop``)
    #: or "error" (an exception stopped it: ``error``, ``exception``)
    status: str = "complete"
    exception: BaseException | None = field(default=None, repr=False, compare=False)

    def summary(self) -> dict:
        """A JSON-ready dict: run identity, metrics, error, files, settings."""
        d = {
            "scenario": self.scenario,
            "mode": self.mode,
            "sole": self.sole,
            "seed": self.seed,
            "status": self.status,
            **self.metrics.to_dict(),
            "error": self.error,
            "n_ticks": self.n_ticks,
            **self.info,
        }
        if self.out_dir is not None:
            d["out_dir"] = str(self.out_dir)
            d["files"] = [str(p) for p in self.files]
        return d


def _flatten(prefix: str, value, out: dict) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    else:
        out[prefix] = value


def truth_row(gt: dict) -> dict:
    """One tick of ground truth (``cosim.simulation.Simulation.ground_truth``) as a flat
    dict: the per-foot sub-dicts become ``{foot}.sole_pos``, ``{foot}.sole_R``,
    ``{foot}.force``, ``{foot}.cop``, ... (the names ``cosim.metrics`` reads)."""
    flat: dict = {}
    _flatten("", gt, flat)
    return flat


def sensor_row(s) -> dict:
    """One tick of ``walking_control.sensors.SensorReadings`` as a flat dict of arrays."""
    return {
        "t": s.t,
        "q": np.asarray(s.q, float),
        "dq": np.asarray(s.dq, float),
        "imu_rotation": np.asarray(s.imu_rotation, float),
        "imu_gyro": np.asarray(s.imu_gyro, float),
        "ft_right": np.asarray(s.ft_right, float),
        "ft_left": np.asarray(s.ft_left, float),
    }


def write_outputs(result: RunResult, out_dir, terrain=None, plots: bool = True) -> list[Path]:
    """Write the logs, ``summary.json`` and (optionally) the figures and the 3-D
    replay ``replay.html`` (``cosim.replay``) of ``result``."""
    from cosim import logs

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    split: dict[str, dict[str, np.ndarray]] = {"truth": {}, "ctrl": {}, "sensors": {}}
    for k, v in result.log.items():
        prefix, name = k.split(".", 1)
        split[prefix][name] = v
    result.out_dir = out
    files = [out / "log.npz", out / "log.csv", out / "summary.json"]
    if plots:
        from cosim.plots import plot_run

        title = f"{result.scenario}, {result.mode}, {result.sole} sole"
        files += plot_run(result.log, out, title=title, terrain=terrain)
        from cosim.replay import write_replay

        files.append(write_replay(result, out / "replay.html", terrain=terrain))
    result.files = files
    logs.write_run_logs(out, split["ctrl"], split["truth"], split["sensors"], summary=result.summary())
    return files
