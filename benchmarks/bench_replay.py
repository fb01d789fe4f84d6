"""Size and build time of ``replay.html`` (cosim.replay) for the 16 s paper walks.

Runs ``paper_flat`` and ``paper_gravel`` with the bed sole, and ``paper_flat`` and
``paper_gravel`` with the modal sole (its deformed foam is in the page:
``cosim.replay_flexible``), in closed loop (16 s plan + 2 s settle = 18 s, 3600
ticks, no figures), then times ``write_replay`` on each result (median of 3 builds;
for the modal sole this includes rebuilding its mode basis) and prints the file size
and how it splits into three.js and the run's data. The replay's size budget
(cosim.replay samples at <= 50 frames per second): an 18 s walk in <= 10 MB.

Run: ``.venv/bin/python benchmarks/bench_replay.py [SCENARIO:SOLE ...]`` (default:
the four cases; a few minutes, the modal walks run at RTF ~0.4).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

from cosim.loop import run_scenario
from cosim.replay import REPLAY_HZ, write_replay
from cosim.replay_page import _libs
from cosim.scenario import load_scenario

CASES = ("paper_flat:bed", "paper_gravel:bed", "paper_flat:modal", "paper_gravel:modal")
REPEATS = 3


def main(cases=CASES) -> None:
    libs = sum(len(v) for v in _libs().values())
    print(f"replay.html at {REPLAY_HZ:g} frames/s; three.js inlined: {libs / 1e6:.2f} MB")
    print(f"{'scenario':14s} {'sole':6s} {'sim s':>6s} {'frames':>7s} {'MB':>6s} {'build s':>8s}")
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            name, sole = case.split(":")
            sc = load_scenario(name)
            terrain = sc.build_terrain()
            res = run_scenario(sc, mode="closed_loop", sole=sole, progress=False)
            path = Path(tmp) / f"{name}_{sole}.html"
            times = []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                write_replay(res, path, terrain=terrain)
                times.append(time.perf_counter() - t0)
            n = len(range(0, res.n_ticks, round(1 / (REPLAY_HZ * res.info["control_period_s"]))))
            print(
                f"{name:14s} {sole:6s} {res.metrics.sim_time_s:6.1f} {n:7d} "
                f"{path.stat().st_size / 1e6:6.2f} {statistics.median(times):8.2f}"
            )


if __name__ == "__main__":
    main(sys.argv[1:] or CASES)
