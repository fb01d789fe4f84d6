"""Benchmark of the flexible soles (cosim.ffrf_sole): the exact FFRF body (``ffrf``)
and the modal sole (``modal``), each against the bed sole in the same run.

1. Rig (one sole under a 19.5 kg block, standing, h = 1 ms) per patch grid and kind:
   ms per step, the per-step contact linearization, and one Newton matrix (Exudyn
   differentiates the FFRF body numerically; the modal sole has no such part).
2. The robot walking in closed loop (``paper_flat`` at 12 x 7 and 8 x 5 patches,
   ``paper_gravel`` at 12 x 7; coarser grids are refused on gravel), the first
   ``--time`` s (default 6 s: the first weight transfer, single support and the
   second transfer; ``--whole`` for the whole walks), each kind and the bed sole in
   the same process: the real-time factor on the wall clock and on the process's CPU
   time (on a shared machine the wall clock also counts other users' load; the ratio
   to the bed sole, run alongside, is the comparable figure), and where each 1 ms
   physics step's CPU time goes: the main thread (controller, sensors, logging),
   the soles' per-step contact linearization (PreStep) and Exudyn's solve (the
   worker thread's rest), with Newton iterations and Jacobian updates per step.

BLAS is limited to one thread (OPENBLAS_NUM_THREADS=1; Simulation does the same with
threadpoolctl): on these small matrices a multithreaded BLAS is several times slower.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from cosim.ffrf_sole import FFRFSoleConfig, SoleRig, build_modes  # noqa: E402

GRIDS = [(4, 3), (8, 5), (12, 7)]
RIG_TIME = 0.3


def _jacobian_ms(mbs, n=3) -> float:
    import exudyn as exu

    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.timeIntegration.numberOfSteps = 1
    ss.timeIntegration.endTime = 1e-3
    sol = exu.MainSolverImplicitSecondOrder()
    sol.InitializeSolver(mbs, ss)
    sol.ComputeNewtonJacobian(mbs, ss)
    t0 = time.perf_counter()
    for _ in range(n):
        sol.ComputeNewtonJacobian(mbs, ss)
    return 1e3 * (time.perf_counter() - t0) / n


def rig_table():
    print(f"1. rig: one sole standing on flat ground, h = 1 ms, {RIG_TIME} s simulated")
    print(
        f"{'kind':>6} {'patches':>8} {'modes':>5} {'RTF':>6} {'ms/step':>8} {'contact':>8} "
        f"{'exudyn':>7} {'Newton matrix ms':>17}"
    )
    for grid in GRIDS:
        cfg = FFRFSoleConfig(patches=grid, max_pitch=1.0)
        modes = build_modes(cfg)
        for kind in ("ffrf", "modal"):
            rig = SoleRig(cfg, modes=modes, kind=kind)
            res = rig.run(t_end=RIG_TIME)
            ms = 1e3 * res.wall_time_s / res.steps
            pre = 1e3 * rig.sole.t_pre_step / res.steps
            jac = _jacobian_ms(rig.mbs)
            print(
                f"{kind:>6} {grid[0]:>4}x{grid[1]:<3} {modes.n_modes:>5} {res.rtf:6.3f} {ms:8.2f} "
                f"{pre:8.2f} {ms - pre:7.2f} {jac:17.2f}"
            )


class _Meter:
    """CPU time per thread of one run: the main thread around the loop, the worker
    thread between its first and last PreStep, and the PreStep work itself."""

    def __init__(self, sim_mod):
        self.sim_mod = sim_mod
        self.orig_pre, self.orig_adv = sim_mod.Simulation._pre_step, sim_mod.Simulation.advance

    def __enter__(self):
        acc = self.acc = {"pre": 0.0, "steps": 0, "w0": None, "w1": None, "m0": None, "m1": None}
        orig_pre, orig_adv = self.orig_pre, self.orig_adv

        def pre(sim, mbs, t):
            c0 = time.thread_time()
            r = orig_pre(sim, mbs, t)
            if getattr(sim, "_metered", False):
                c1 = time.thread_time()
                if acc["w0"] is None:
                    acc["w0"], acc["it0"] = c0, (sim.solver.it.newtonStepsCount, sim.solver.it.newtonJacobiCount)
                acc["pre"] += c1 - c0
                acc["steps"] += 1
                acc["w1"], acc["it1"] = c1, (sim.solver.it.newtonStepsCount, sim.solver.it.newtonJacobiCount)
            return r

        def adv(sim, q, duration=0.005):
            sim._metered = True
            if acc["m0"] is None:
                acc["m0"] = (time.thread_time(), time.perf_counter(), time.process_time())
            orig_adv(sim, q, duration)
            acc["m1"] = (time.thread_time(), time.perf_counter(), time.process_time())

        self.sim_mod.Simulation._pre_step, self.sim_mod.Simulation.advance = pre, adv
        return self

    def __exit__(self, *exc):
        self.sim_mod.Simulation._pre_step, self.sim_mod.Simulation.advance = self.orig_pre, self.orig_adv

    def report(self) -> dict:
        a = self.acc
        n = a["steps"]
        sim_t = n * 1e-3
        main = a["m1"][0] - a["m0"][0]
        wall = a["m1"][1] - a["m0"][1]
        cpu = a["m1"][2] - a["m0"][2]
        worker = a["w1"] - a["w0"]
        it = np.subtract(a["it1"], a["it0"])
        return {
            "sim_s": sim_t,
            "rtf_wall": sim_t / wall,
            "rtf_cpu": sim_t / cpu,
            "main_ms": 1e3 * main / n,
            "pre_ms": 1e3 * a["pre"] / n,
            "exudyn_ms": 1e3 * (worker - a["pre"]) / n,
            "newton": it[0] / n,
            "jac100": 100 * it[1] / n,
        }


def walk(scenario, sole, seconds, patches=None) -> dict:
    from cosim import simulation as sim_mod
    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    sc = load_scenario(scenario)
    if seconds is not None:
        sc = replace(sc, max_time=seconds)
    with _Meter(sim_mod) as meter:
        res = run_scenario(sc, sole=sole, progress=False, plots=False, ffrf_patches=patches if sole != "bed" else None)
    out = meter.report()
    out["error"] = res.error
    return out


def walk_table(seconds):
    span = "whole walks" if seconds is None else f"first {seconds:g} s"
    print(
        f"\n2. robot, closed loop, {span}; CPU ms per 1 ms step: main thread / soles' PreStep / "
        "Exudyn; ratio = RTF / the bed sole's RTF in this run"
    )
    print(
        f"{'scenario':>13} {'sole':>6} {'patches':>7} {'RTF wall':>8} {'RTF cpu':>8} {'ratio':>6} "
        f"{'main':>6} {'PreStep':>7} {'Exudyn':>7} {'Newton':>7} {'Jac/100':>7}  error"
    )
    cases = [("paper_flat", (12, 7)), ("paper_flat", (8, 5)), ("paper_gravel", (12, 7))]
    bed = {}
    for scenario, grid in cases:
        if scenario not in bed:
            bed[scenario] = walk(scenario, "bed", seconds)
            _row(scenario, "bed", None, bed[scenario], bed[scenario])
        for sole in ("modal", "ffrf"):
            _row(scenario, sole, grid, walk(scenario, sole, seconds, grid), bed[scenario])


def _row(scenario, sole, grid, r, bed):
    g = "x".join(map(str, grid)) if grid else "-"
    print(
        f"{scenario:>13} {sole:>6} {g:>7} {r['rtf_wall']:8.3f} {r['rtf_cpu']:8.3f} "
        f"{r['rtf_cpu'] / bed['rtf_cpu']:6.3f} {r['main_ms']:6.3f} {r['pre_ms']:7.3f} {r['exudyn_ms']:7.3f} "
        f"{r['newton']:7.2f} {r['jac100']:7.1f}  {r['error'] or '-'}",
        flush=True,
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--time", type=float, default=6.0, help="simulated seconds of each walk (default 6)")
    ap.add_argument("--whole", action="store_true", help="whole walks instead of --time")
    ap.add_argument("--no-rig", action="store_true", help="skip the rig table")
    args = ap.parse_args(argv)
    if not args.no_rig:
        rig_table()
    walk_table(None if args.whole else args.time)


if __name__ == "__main__":
    main()
