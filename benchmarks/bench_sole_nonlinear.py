"""Benchmarks of the nonlinear sole: ``softsole stiffness``'s computation
(``compute_stiffness`` at the defaults: K6 + the contact J(μ0)), one neo-Hookean
element assembly (compiled and numpy), one contact solve at nominal load (default
mesh, flat ground), J(μ0) linearization, one surrogate-estimator evaluation; wall
time and peak memory (tracemalloc, Python allocations incl. numpy) of each.  Plain
script: prints its figures."""

from __future__ import annotations

import functools
import time
import tracemalloc

import numpy as np

from sole_fem.contact import SoleContact
from sole_fem.estimator import LinearEstimator, SurrogateEstimator
from sole_fem.linearize import linearize
from sole_fem.material import Material
from sole_fem.mesh import box_mesh
from sole_fem.model import SoleModel
from sole_fem.stiffness import DEFAULT_MESH, compute_stiffness

LAST_CPU = 0.0


def measure(fn, repeat=1):
    """(result, mean wall time s, peak traced memory MiB); the time is taken without
    tracemalloc (which slows allocation-heavy code), the memory in a second run.  The
    process CPU time per call is left in ``LAST_CPU`` (s; on a shared machine the wall
    time can be much longer)."""
    t0 = time.perf_counter()
    c0 = time.process_time()
    for _ in range(repeat):
        out = fn()
    dt = (time.perf_counter() - t0) / repeat
    global LAST_CPU
    LAST_CPU = (time.process_time() - c0) / repeat
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return out, dt, peak / 2**20


def main():
    compute_stiffness()  # warm-up (numba cache)
    walls, cpus = [], []
    for _ in range(5):
        c0 = time.process_time()
        walls.append(compute_stiffness().wall_time_s)
        cpus.append(time.process_time() - c0)
    print(
        f"softsole stiffness (compute_stiffness, defaults): wall_time_s best {min(walls):.3f} / "
        f"median {np.median(walls):.3f} s, CPU best {min(cpus):.3f} s (5 runs)"
    )
    sole = SoleModel.default()
    mesh = box_mesh(sole.length, sole.width, sole.thickness, *DEFAULT_MESH)
    sc = SoleContact(mesh, Material(), model="neo_hookean")
    u = np.random.default_rng(0).normal(0, 1e-5, sc.fe.ndof)
    for name, fn in (("compiled", sc.fe.force_and_tangent), ("numpy", sc.fe.force_and_tangent_numpy)):
        _, dt, mem = measure(functools.partial(fn, u, sc.law), repeat=5)
        print(
            f"neo-Hookean force + tangent assembly ({name}), {len(sc.fe.conn)} hexes: "
            f"{dt * 1e3:.1f} ms wall ({LAST_CPU * 1e3:.1f} ms CPU), peak {mem:.1f} MiB"
        )
    mu0 = sole.mu0
    sc.solve(mu=mu0)  # warm-up
    res, dt, mem = measure(lambda: sc.solve(mu=mu0))
    print(
        f"contact solve, nominal load, mesh {DEFAULT_MESH} ({mesh.p.shape[1]} nodes): "
        f"{dt:.3f} s wall ({LAST_CPU:.3f} s CPU), {res.iterations} iterations, peak {mem:.1f} MiB"
    )
    mu1 = np.array([0, 0, sole.fz0, 0.06, 0.02, 0])
    res, dt, mem = measure(lambda: sc.solve(mu=mu1))
    print(
        f"contact solve, nominal load + CoP (60, 20) mm: {dt:.3f} s wall ({LAST_CPU:.3f} s CPU), "
        f"{res.iterations} iterations, "
        f"{100 * res.contact_fraction:.0f} % nodes in contact, peak {mem:.1f} MiB"
    )
    _, dt, mem = measure(lambda: linearize(sc, fz0=sole.fz0))
    print(f"J(mu0) by linearization (solve + tangent): {dt:.3f} s wall ({LAST_CPU:.3f} s CPU), peak {mem:.1f} MiB")
    est = SurrogateEstimator.load()
    mu = np.array([3.0, -2.0, 150.0, 0.03, -0.01, 0.1])
    est(mu)
    n = 20000
    _, dt, mem = measure(lambda: est(mu), repeat=n)
    print(
        f"surrogate estimator, one evaluation: {dt * 1e6:.1f} us wall ({LAST_CPU * 1e6:.1f} us CPU), "
        f"peak {mem * 1024:.1f} KiB"
    )
    lin = LinearEstimator(sole, "dsp")
    _, dt, _ = measure(lambda: lin(mu), repeat=n)
    print(f"linear estimator (paper k_f), one evaluation: {dt * 1e6:.1f} us wall ({LAST_CPU * 1e6:.1f} us CPU)")


if __name__ == "__main__":
    main()
