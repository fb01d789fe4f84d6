"""Benchmark: linear sole FEM — time to K6 and J(μ0) at the default mesh, peak memory.

Plain script (``make bench`` runs it); prints its figures, asserts nothing about time.
"""

from __future__ import annotations

import resource
import time
import tracemalloc

import numpy as np

from sole_fem.calibration import calibrate_grid
from sole_fem.linear import assemble, condense_plate
from sole_fem.material import Material
from sole_fem.mesh import box_mesh
from sole_fem.model import SoleModel
from sole_fem.stiffness import DEFAULT_MESH, DEFAULT_SIZE, compute_stiffness


def best_of(fn, n=5):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times)), out


def peak_mib(fn):
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 2**20


def main() -> None:
    mat = Material()
    mesh = box_mesh(*DEFAULT_SIZE, *DEFAULT_MESH)
    print(f"default mesh {DEFAULT_MESH}: {mesh.p.shape[1]} nodes, {mesh.t.shape[1]} hexes, {3 * mesh.p.shape[1]} DOFs")
    compute_stiffness(jacobian_method="linear_chain_rule")  # warm-up (imports)

    t_asm, m_asm, mats = best_of(lambda: assemble(mesh, mat, with_mass=False))
    t_con, m_con, cond = best_of(lambda: condense_plate(mats))
    t_mass, _, _ = best_of(lambda: assemble(mesh, mat, with_mass=True))
    print(f"assemble K:                 best {t_asm * 1e3:7.1f} ms, median {m_asm * 1e3:7.1f} ms")
    print(f"assemble K and M:           best {t_mass * 1e3:7.1f} ms")
    print(f"plate condensation (K6):    best {t_con * 1e3:7.1f} ms, median {m_con * 1e3:7.1f} ms")
    t_all, m_all, res = best_of(lambda: compute_stiffness(jacobian_method="linear_chain_rule"))
    print(
        f"K6 + J(mu0) + delta0, linear chain rule (compute_stiffness): best {t_all:.3f} s, "
        f"median {m_all:.3f} s  (aim <= 0.5 s)"
    )
    t_def, m_def, res_def = best_of(lambda: compute_stiffness(), n=2)
    print(f"K6 + J(mu0) + delta0, default method {res_def.jacobian_method!r}: best {t_def:.3f} s, median {m_def:.3f} s")
    print(
        f"peak traced memory, linear K6 + J:   {peak_mib(lambda: compute_stiffness(jacobian_method='linear_chain_rule')):.1f} MiB"
    )
    print(f"peak traced memory, default method:  {peak_mib(lambda: compute_stiffness()):.1f} MiB")

    sole = SoleModel.default()
    t_cal, _, grid = best_of(lambda: calibrate_grid(sole), n=20)
    err = grid.diagonal_errors()
    print(
        f"grid-of-contacts calibration 12x7: {t_cal * 1e3:.2f} ms, diagonal errors % "
        + " ".join(f"{100 * e:+.3f}" for e in err)
    )
    print("K6 diagonal (N/m, N m/rad): " + " ".join(f"{v:.6g}" for v in np.diag(res.K6)))
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"process max RSS: {rss:.0f} MiB")


if __name__ == "__main__":
    main()
