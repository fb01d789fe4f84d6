"""Memory a co-simulated walk needs per control tick, and the stiffness command's
peak memory per mesh: the figures behind the refusals of ``run_scenario``
(``cosim.loop.RUN_BYTES_PER_TICK``) and ``softsole stiffness``
(``sole_fem.cli.memory_estimate``).

Each case runs in a fresh process and reports that process's peak resident memory
(``ru_maxrss``):

1. ``softsole walk`` on ``paper_flat`` (bed sole, closed loop, logs and no plots)
   cut at two simulated lengths; the difference over the difference in ticks is the
   memory per tick (log rows, stacked arrays, the CSV text);
2. ``softsole stiffness --mesh ...`` for both J(μ0) methods, against the estimate.

Run: ``.venv/bin/python benchmarks/bench_run_memory.py`` (a few minutes; add
``--big`` for the 60 x 36 x 10 mesh, ~4 min and 2.5 GB more).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

WALK_SECONDS = (2.0, 12.0)
MESHES = [(8, 5, 2), (22, 13, 4), (32, 19, 6), (44, 26, 8)]
BIG = (60, 36, 10)

CHILD = """
import json, resource, sys
from dataclasses import replace
from cosim.loop import run_scenario
from cosim.scenario import load_scenario
sc = replace(load_scenario("paper_flat"), max_time=float(sys.argv[1]))
res = run_scenario(sc, progress=False, plots=False, out_dir=sys.argv[2])
print(json.dumps({"ticks": res.n_ticks, "maxrss_kB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def _walk(seconds: float, out: Path) -> dict:
    r = subprocess.run(
        [sys.executable, "-c", CHILD, str(seconds), str(out)], capture_output=True, text=True, check=True
    )
    return json.loads(r.stdout.strip().splitlines()[-1])


STIFFNESS = """
import contextlib, io, resource, sys
from cosim.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    code = main(["stiffness", "--json", "--jacobian", sys.argv[1], "--mesh", *sys.argv[2:]])
print(code, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def _stiffness(mesh, method: str) -> float:
    r = subprocess.run(
        [sys.executable, "-c", STIFFNESS, method, *map(str, mesh)], capture_output=True, text=True, check=True
    )
    code, kb = r.stdout.split()[-2:]
    if code != "0":
        raise RuntimeError(f"softsole stiffness --mesh {mesh} exited {code}: {r.stderr.strip()}")
    return int(kb) * 1024.0


def main() -> None:
    from cosim.loop import RUN_BYTES_PER_TICK
    from sole_fem.cli import memory_estimate, n_unknowns

    with tempfile.TemporaryDirectory() as tmp:
        a, b = (_walk(s, Path(tmp) / f"w{i}") for i, s in enumerate(WALK_SECONDS))
    per_tick = (b["maxrss_kB"] - a["maxrss_kB"]) * 1024.0 / (b["ticks"] - a["ticks"])
    print(
        f"walk paper_flat (bed): {a['ticks']} ticks -> {a['maxrss_kB'] / 1024:.0f} MB peak, "
        f"{b['ticks']} ticks -> {b['maxrss_kB'] / 1024:.0f} MB peak: {per_tick / 1000:.1f} kB per tick "
        f"(run_scenario plans for {RUN_BYTES_PER_TICK / 1000:.0f} kB)"
    )
    meshes = MESHES + ([BIG] if "--big" in sys.argv else [])
    print(f"{'mesh':>12s} {'unknowns':>9s} {'method':>20s} {'peak MB':>8s} {'estimate MB':>12s}")
    for method in ("linear_chain_rule", "contact_neo_hookean"):
        for mesh in meshes:
            peak = _stiffness(mesh, method)
            print(
                f"{'x'.join(map(str, mesh)):>12s} {n_unknowns(mesh):9d} {method:>20s} {peak / 2**20:8.0f} "
                f"{memory_estimate(mesh, method) / 2**20:12.0f}"
            )


if __name__ == "__main__":
    main()
