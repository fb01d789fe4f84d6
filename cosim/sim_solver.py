"""Exudyn's time integration of ``cosim.simulation.Simulation``: its settings.

Exudyn's implicit generalized-α (spectral radius 0.8, modified Newton), **step
h = 1 ms** by default. Why: the stiffest dynamics are the servos on the light
hand/finger links (up to ~1000 rad/s) and the contact (foam sole ~170 rad/s, rigid
sole ~700 rad/s vertical modes); the implicit scheme is stable there with ω h ≤ 1
and damps the unresolved finger modes numerically, while the foam mode is resolved
with ~37 steps per period. Prototypes found explicit schemes unstable above 1e-4 s.
The step-size study in ``benchmarks/bench_simulation.py`` (squatting from the
placement, against h = 0.25 ms): COM within 1.5 mm at 1 ms and 0.6 mm at 0.5 ms,
i.e. first order, as expected from the linearly implicit contact
(``cosim.simulation``). After settling, runs at different h differ by 0.1-0.6 mm in
COM and stop converging: the sticking tangential springs lock in slightly different
shear states (friction makes the state path dependent). Newton: modified Newton,
relative tolerance 1e-4 (against 1e-6: COM within 0.2 µm, forces within 1 mN),
absolute 1e-7 (:data:`NEWTON_ABSOLUTE_TOLERANCE`).
"""

from __future__ import annotations

__all__ = [
    "RUN_HORIZON",
    "SPECTRAL_RADIUS",
    "NEWTON_RELATIVE_TOLERANCE",
    "NEWTON_ABSOLUTE_TOLERANCE",
    "FFRF_MIN_STEP",
    "simulation_settings",
]

RUN_HORIZON = 1.0e5  # s, end time handed to Exudyn (the caller decides when to stop)
SPECTRAL_RADIUS = 0.8
NEWTON_RELATIVE_TOLERANCE = 1e-4  # measured: COM within 0.2 µm, forces within 1 mN of 1e-6
# residual units are N and N·m; the contact object's K q - f cancels terms of up to
# ~1e7 N (rigid sole) with round-off ~1e-9 N, so Exudyn's default 1e-10 is below
# the noise floor and made Newton fail when standing still
NEWTON_ABSOLUTE_TOLERANCE = 1e-7
#: smallest adaptive step with the FFRF soles, s (below it the run stops with an error)
FFRF_MIN_STEP = 1.0e-4


def simulation_settings(step_size: float, flexible: bool):
    """Exudyn ``SimulationSettings`` of a run with integration step ``step_size`` [s]
    (adaptive below it); ``flexible``: the soles are FFRF / modal bodies (a smallest
    step, and the sparse linear solver)."""
    import exudyn as exu

    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    # one SolveSteps call runs the whole simulation in a worker thread (cosim.sim_worker)
    ti.endTime = RUN_HORIZON
    ti.numberOfSteps = int(round(RUN_HORIZON / step_size))
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = SPECTRAL_RADIUS
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = NEWTON_RELATIVE_TOLERANCE
    ti.newton.absoluteTolerance = NEWTON_ABSOLUTE_TOLERANCE
    ti.adaptiveStep = True
    if flexible:
        # a flexible-sole run whose Newton fails stops with an error instead of
        # crawling at tiny steps
        ti.minimumStepSize = FFRF_MIN_STEP
        # 40 + 2 (7 + m) coordinates in blocks: Exudyn's own dense LU took 7.5 ms per
        # factorization at m = 93, the sparse LU ~0.9 ms (its solver timers on
        # paper_flat, non-"fast" build)
        if hasattr(ss, "linearSolver"):  # Exudyn >= 1.12 (linearSolverType is deprecated)
            ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        else:  # pragma: no cover
            ss.linearSolverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = 1e10
    ss.show.computationTime = False
    ss.show.statistics = False
    return ss
