"""Benchmark of the FFRF sole (cosim.ffrf_sole, linearized contact scheme).

1. Standalone rig (one sole under a 19.5 kg block, standing on flat ground, h = 1 ms),
   per patch grid (modes = 3 in-plane + px·py patch + 6 HCB interface modes): mode
   basis build time, RTF, ms per step split into the per-step contact linearization
   (Python: anchors + the linear patch law, K and D of the sole's ~100 coordinates)
   and Exudyn (the FFRF body, the joint, generalized-α), and the cost of one Newton
   Jacobian of the rig (Exudyn differentiates the FFRF body numerically). Then
   least-squares lines ms/step = a + b · n_modes (b: the cost of each added mode).
2. The robot: the first 3.2 s of ``paper_flat`` in closed loop on two FFRF soles
   (default 12 x 7 patches, then the 8 x 5 grid allowed on flat ground)
   (double support, the first weight transfer, the start of single support): RTF,
   the loop's split (physics / controller / sensors), within the physics the soles'
   linearization, and Exudyn's Newton iterations and Jacobian updates — each update
   is where most of the single-support time goes.

BLAS is limited to one thread (OPENBLAS_NUM_THREADS=1; Simulation does the same with
threadpoolctl): on these small matrices a multithreaded BLAS is several times slower.
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from cosim.ffrf_sole import FFRFSoleConfig, SoleRig, build_modes  # noqa: E402

GRIDS = [(4, 3), (6, 4), (8, 5), (12, 7)]
T_END = 0.3
WALK_TIME = 3.2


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
    rows = []
    print(f"FFRF sole rig, standing, flat ground, h = 1 ms, {T_END} s simulated")
    print(f"{'patches':>8} {'modes':>5} {'build s':>8} {'RTF':>6} {'ms/step':>8} {'contact':>8} "
          f"{'exudyn':>7} {'Jacobian ms':>12}")
    for grid in GRIDS:
        cfg = FFRFSoleConfig(patches=grid, max_pitch=1.0)
        t0 = time.perf_counter()
        modes = build_modes(cfg)
        t_build = time.perf_counter() - t0
        rig = SoleRig(cfg, modes=modes)
        res = rig.run(t_end=T_END)
        ms = 1e3 * res.wall_time_s / res.steps
        pre = 1e3 * rig.sole.t_pre_step / res.steps
        jac = _jacobian_ms(rig.mbs)
        rows.append((modes.n_modes, ms, jac))
        print(f"{grid[0]:>4}x{grid[1]:<3} {modes.n_modes:>5} {t_build:8.2f} {res.rtf:6.3f} {ms:8.2f} "
              f"{pre:8.2f} {ms - pre:7.2f} {jac:12.1f}")
    n, ms, jac = np.array(rows).T
    b, a = np.polyfit(n, ms, 1)
    print(f"cost per added mode: {b:.3f} ms/step (fit ms/step = {a:.2f} + {b:.3f} n_modes); "
          f"the Jacobian grows ~ n_modes^{np.polyfit(np.log(n), np.log(jac), 1)[0]:.1f}")
    print("mode basis build split (12x7):", {k: round(v, 2) for k, v in modes.timings.items()})


def walk_slice(patches=None):
    from cosim import simulation as sim_mod
    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    counts = {"newton": 0, "jacobians": 0, "pre_step_s": 0.0}
    orig = sim_mod.Simulation.advance

    def advance(self, q, duration=0.005):
        it = self.solver.it
        n0, j0 = it.newtonStepsCount, it.newtonJacobiCount
        orig(self, q, duration)
        counts["newton"] += it.newtonStepsCount - n0
        counts["jacobians"] += it.newtonJacobiCount - j0
        counts["pre_step_s"] = self.stats["pre_step_s"]

    sim_mod.Simulation.advance = advance
    try:
        sc = replace(load_scenario("paper_flat"), max_time=WALK_TIME)
        res = run_scenario(sc, sole="ffrf", progress=False, plots=False, ffrf_patches=patches)
    finally:
        sim_mod.Simulation.advance = orig
    s = res.summary()
    steps = int(round(s["sim_time_s"] / 1e-3))
    split = s["wall_split_s"]
    grid = "x".join(map(str, s.get("ffrf_patches") or ("?",)))
    print(f"\nrobot on two FFRF soles ({grid} patches), paper_flat closed loop, first {s['sim_time_s']:.1f} s "
          f"(error: {s['error'] or 'none'}): RTF {s['rtf']:.3f}, {1e3 * s['wall_time_s'] / steps:.1f} ms "
          f"per 1 ms step")
    print(f"  loop split (s): {split}")
    print(f"  within physics: contact linearization {counts['pre_step_s']:.1f} s "
          f"({1e3 * counts['pre_step_s'] / steps:.2f} ms/step), Exudyn "
          f"{split['physics'] - counts['pre_step_s']:.1f} s; Newton iterations "
          f"{counts['newton'] / steps:.2f}/step, Jacobian updates {counts['jacobians']} "
          f"({counts['jacobians'] / steps * 100:.1f} per 100 steps)")


def main():
    rig_table()
    walk_slice()
    walk_slice((8, 5))  # the coarser grid allowed on flat ground


if __name__ == "__main__":
    main()
