"""Exudyn's time-integration settings of the simulation."""

import pytest

from cosim.sim_solver import (
    FFRF_MIN_STEP,
    NEWTON_ABSOLUTE_TOLERANCE,
    NEWTON_RELATIVE_TOLERANCE,
    RUN_HORIZON,
    SPECTRAL_RADIUS,
    simulation_settings,
)


@pytest.mark.parametrize("flexible", [False, True])
def test_settings_are_the_implicit_scheme_with_the_stated_tolerances(flexible):
    import exudyn as exu

    ss = simulation_settings(1e-3, flexible=flexible)
    ti = ss.timeIntegration
    assert ti.endTime == RUN_HORIZON
    assert ti.numberOfSteps == round(RUN_HORIZON / 1e-3)
    assert ti.generalizedAlpha.spectralRadius == SPECTRAL_RADIUS == 0.8
    assert ti.newton.useModifiedNewton and ti.adaptiveStep
    assert ti.newton.relativeTolerance == NEWTON_RELATIVE_TOLERANCE
    assert ti.newton.absoluteTolerance == NEWTON_ABSOLUTE_TOLERANCE
    assert not ss.solution.file.write
    sparse = ss.linearSolver.solverType == exu.LinearSolverType.EigenSparse
    if flexible:
        assert ti.minimumStepSize == FFRF_MIN_STEP and sparse
    else:
        assert ti.minimumStepSize < FFRF_MIN_STEP and not sparse
