"""Benchmark of the FFRF sole (cosim.ffrf_sole): real-time factor of the standalone rig
(one sole under a 19.5 kg block, standing on flat ground, h = 1 ms), the time split,
and the cost of each added mode.

Prints, per patch grid (modes = 3 in-plane + px·py patch + 6 HCB interface modes):
mode-basis build time, RTF, ms per step, and the split of the step time into the
Python contact force, its Jacobian, the per-step anchor update, and the rest (Exudyn:
the FFRF body, the joint to the block, the generalized-α solver). Then a least-squares
line ms/step = a + b · n_modes, b being the cost per added mode.

BLAS is limited to one thread (OPENBLAS_NUM_THREADS=1): with several agents on two
cores, multithreaded BLAS on these small matrices is up to 50× slower.
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402

from cosim.ffrf_sole import FFRFSoleConfig, SoleRig, build_modes  # noqa: E402

GRIDS = [(4, 3), (6, 4), (8, 5), (12, 7)]
T_END = 0.3


def main():
    rows = []
    print(f"FFRF sole rig, standing, flat ground, h = 1 ms, {T_END} s simulated")
    print(f"{'patches':>8} {'modes':>5} {'build s':>8} {'RTF':>6} {'ms/step':>8} {'force':>7} "
          f"{'jac':>6} {'anchor':>7} {'exudyn':>7}  (ms/step)  calls/step")
    for grid in GRIDS:
        cfg = FFRFSoleConfig(patches=grid, max_pitch=1.0)
        t0 = time.perf_counter()
        modes = build_modes(cfg)
        t_build = time.perf_counter() - t0
        rig = SoleRig(cfg, modes=modes)
        res = rig.run(t_end=T_END)
        c = rig.sole.contact
        ms = 1e3 * res.wall_time_s / res.steps
        f, j, a = (1e3 * v / res.steps for v in (c.t_force, c.t_jac, rig.sole.t_pre_step))
        rows.append((modes.n_modes, ms))
        print(f"{grid[0]:>4}x{grid[1]:<3} {modes.n_modes:>5} {t_build:8.2f} {res.rtf:6.3f} {ms:8.2f} "
              f"{f:7.2f} {j:6.2f} {a:7.2f} {ms - f - j - a:7.2f}  {res.force_calls / res.steps:9.1f}")
    n, ms = np.array(rows).T
    b, a = np.polyfit(n, ms, 1)
    print(f"cost per added mode: {b:.3f} ms/step (fit ms/step = {a:.2f} + {b:.3f} n_modes)")
    print("default (12x7 patches, 18.7 x 18.6 mm pitch, 93 modes): RTF above; "
          "mode split build times:", {k: round(v, 2) for k, v in modes.timings.items()})


if __name__ == "__main__":
    main()
