"""Benchmark: campaign throughput — runs per minute serially and on a LocalCluster of
1 and 2 workers, and the scaling efficiency (rate with 2 workers / twice the rate with 1).

The campaign: the smoke scenario (``data/campaigns/scenarios/smoke_step.toml``, 2
footsteps on gravel, 6.1 s simulated) on ``--runs`` stone beds (a grid over the
terrain seed). Wall times include starting the cluster and each worker's first
imports, as a user sees them; the per-run median (``run_wall_s``) is printed too.
The machine's load average is printed with the figures: on a shared machine the
numbers depend on what else runs.
"""

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from cosim.campaign.runner import run_campaign
from cosim.campaign.spec import CAMPAIGN_DIR, load_spec


def _spec(folder: Path, runs: int) -> Path:
    p = folder / "bench.toml"
    scenario = CAMPAIGN_DIR / "scenarios" / "smoke_step.toml"
    p.write_text(
        f'name = "bench"\nscenario = "{scenario}"\ndesign = "grid"\n[factors]\n'
        f"terrain_seed = {{ levels = {list(range(100, 100 + runs))} }}\n"
    )
    return p


def measure(workers: int, runs: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        spec = load_spec(_spec(Path(tmp), runs))
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        res = run_campaign(spec, Path(tmp) / "out", workers=workers, progress=False, report=False)
        wall = time.perf_counter() - t0
    per_run = [r["run_wall_s"] for r in res.rows]
    return {
        "workers": workers,
        "runs": len(res.rows),
        "wall_s": wall,
        "runs_per_min": 60 * len(res.rows) / wall,
        "median_run_s": statistics.median(per_run),
        "load_before": load0,
        "load_after": os.getloadavg()[0],
        "success": sum(r["outcome"] == "success" for r in res.rows),
    }


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=8, help="walks per measurement (default 8)")
    ap.add_argument(
        "--workers", type=int, nargs="+", default=[0, 1, 2], help="worker counts to measure (0: serial in this process)"
    )
    a = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    rates = {}
    for w in a.workers:
        m = measure(w, a.runs)
        rates[w] = m["runs_per_min"]
        label = "serial" if w == 0 else f"{w} worker{'s' if w > 1 else ''}"
        print(
            f"{label:10s} {m['runs']} runs in {m['wall_s']:6.1f} s: {m['runs_per_min']:5.2f} runs/min "
            f"(median run {m['median_run_s']:.1f} s; {m['success']} walked; load average "
            f"{m['load_before']:.1f} -> {m['load_after']:.1f}; {os.cpu_count()} cores)",
            flush=True,
        )
    if 1 in rates and 2 in rates:
        print(
            f"scaling efficiency 1 -> 2 workers: {rates[2] / (2 * rates[1]):.2f} (speed-up {rates[2] / rates[1]:.2f}x)"
        )
