"""The contact the controller samples, as a function of the physics step: the walk that
the time-step convergence test (``tests/test_step_convergence.py``) and its benchmark
(``benchmarks/bench_simulation.py``) both run."""

from __future__ import annotations

import time

import numpy as np

#: The controller's period, s: the contact is sampled at its ticks.
TICK = 0.005


def walk_contacts(h: float, seconds: float) -> tuple[np.ndarray, float]:
    """``paper_flat`` in closed loop on the bed sole with noise-free sensors at physics
    step ``h`` [s], for ``seconds``: per 5 ms tick, each foot's contact F_z [N] and CoP
    (x, y) [m] (columns right F_z, x, y, left F_z, x, y; the CoP NaN below 1 N) from the
    ground-truth contact wrench in the sole frame (without the foot's own weight and
    inertia); and the wall time of the loop [s]."""
    from cosim.scenario import load_scenario
    from cosim.simulation import Simulation
    from walking_control.controller import Controller
    from walking_control.robot_model import half_sitting_joints

    sc = load_scenario("paper_flat")
    sim = Simulation(
        sole="bed",
        terrain=sc.build_terrain(),
        sole_model=sc.build_sole_model(),
        noise=None,
        servo_gains=sc.build_servo_gains(),
        step_size=h,
    )
    ctrl = Controller(sc.build_plan(), sc.build_sole_model(), "closed_loop", None)
    sim.reset(half_sitting_joints())
    rows = []
    w0 = time.perf_counter()
    try:
        for _ in range(int(round(seconds / TICK))):
            s = sim.read_sensors()
            gt = sim.ground_truth()
            row = []
            for foot in ("right", "left"):
                W, p = gt[foot]["wrench"], gt[foot]["sole_pos"]
                fz = W[2]
                row += [fz, p[0] - W[4] / fz if fz > 1 else np.nan, p[1] + W[3] / fz if fz > 1 else np.nan]
            rows.append(row)
            sim.advance(np.asarray(ctrl.step(s, s.t), float), TICK)
    finally:
        sim.close()
    return np.array(rows), time.perf_counter() - w0
