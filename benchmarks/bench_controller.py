"""Benchmark: wall time of one walking-controller step (all blocks, QP included).

Same figures as ``softsole bench``: the paper's plan driven by the kinematic
spring-sole test plant; prints the step's median/p99 and the per-block split, for the
"default" and the "paper" controller presets (``--controller`` to pick one).
Aim: median <= 150 us, p99 <= 400 us.
"""

import argparse
import json

from walking_control.bench_cli import bench_controller, format_report

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ticks", type=int, default=0, help="ticks to time (0 = whole plan)")
    ap.add_argument("--controller", action="append", help="preset or .toml (repeatable; default: default and paper)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    runs = [
        bench_controller(a.ticks, "closed_loop", progress=False, controller=c)
        for c in (a.controller or ["default", "paper"])
    ]
    print(json.dumps(runs, indent=2) if a.json else "\n\n".join(format_report(r) for r in runs))
