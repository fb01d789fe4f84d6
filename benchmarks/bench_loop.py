"""Real-time factor of the full co-simulation loop (physics + 200 Hz controller).

For each (scenario, sole) it runs the first ``SIM_SECONDS`` of the walk (standing
hold, the first weight transfer) and prints the RTF (simulated s / wall s) and
where the loop's time goes (physics, controller, sensor and ground-truth reads).
Aims: RTF >= 1 with the bed sole on flat ground, >= 0.5 on gravel.
Whole walks' RTFs are in each run's summary.json (``softsole walk``/``ablation``).

Run: ``.venv/bin/python benchmarks/bench_loop.py`` (about a minute).
"""

from __future__ import annotations

import time

from cosim.loop import run_scenario
from cosim.scenario import load_scenario

SIM_SECONDS = 3.0
CASES = [("paper_flat", "bed"), ("paper_flat", "rigid"), ("paper_gravel", "bed"), ("paper_gravel", "rigid")]


def main() -> None:
    print(f"co-simulation loop, first {SIM_SECONDS:.1f} s of each walk, closed loop")
    print(f"{'scenario':14s} {'sole':6s} {'RTF':>6s} {'wall s':>7s}  split of the loop's wall time")
    for name, sole in CASES:
        sc = load_scenario(name).with_overrides(max_time=SIM_SECONDS)
        t0 = time.perf_counter()
        res = run_scenario(sc, mode="closed_loop", sole=sole, seed=0, progress=False)
        setup = time.perf_counter() - t0 - res.metrics.wall_time_s
        split = res.info["wall_split_s"]
        total = sum(split.values()) or 1.0
        parts = ", ".join(f"{k} {100 * v / total:.0f}%" for k, v in split.items())
        print(
            f"{name:14s} {sole:6s} {res.metrics.rtf:6.2f} {res.metrics.wall_time_s:7.2f}  {parts}"
            f"  (set-up {setup:.1f} s, physics step {res.info.get('physics_step_s')})"
        )


if __name__ == "__main__":
    main()
