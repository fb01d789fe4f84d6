"""Benchmark: wall time of one walking-controller step (all blocks, QP included).

Same figures as ``softsole bench``: the paper's plan driven by the kinematic
spring-sole test plant; prints the step's median/p99 and the per-block split.
Aim: median <= 500 us, p99 <= 1.5 ms on the CI machine.
"""
import argparse
import json

from walking_control.cli import bench_controller, format_report

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ticks", type=int, default=0, help="ticks to time (0 = whole plan)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    r = bench_controller(a.ticks, "closed_loop", progress=False)
    print(json.dumps(r, indent=2) if a.json else format_report(r))
