"""The controller reproduces its recorded reference run (``tests/reference_run.py``).

The reference: the benchmark plan (``softsole bench``'s run: the paper's plan, closed
loop, kinematic spring-sole test plant) for the "default" preset (whole plan, 3201
ticks) and the "paper" preset (its first 340 ticks: beyond, its unstable loop amplifies
a 1e-12 change ×2 per tick — ``reference_run.PRESETS``). Regenerate it only for an
intended change of the controller's outputs::

    .venv/bin/python tests/reference_run.py

Tolerance: each signal must match to 1e-9 × max(1, its largest magnitude over the run).
Two signals amplify the QP's own solver tolerance beyond that, measured by rerunning the
reference with ProxSuite's eps_abs = 1e-13 instead of 1e-12 (the minimizer moves by
~1e-12): the online T_p estimate (a ratio of small ZMP increments) moved by 5.5e-8 s and
the admittance rates (λ_a J⁻¹ times a wrench error) by 2.3e-9; they are compared to
1e-6 s and 1e-7 (rad/s, m/s) respectively — still far below their physical resolution.
"""

import numpy as np
import pytest
import reference_run

#: signal -> absolute tolerance replacing the default (see the module docstring)
LOOSER = {"tp_est": 1e-6, "adm_rate_right": 1e-7, "adm_rate_left": 1e-7}


@pytest.fixture(scope="module")
def reference():
    with np.load(reference_run.REFERENCE) as f:
        return {k: f[k] for k in f.files}


@pytest.mark.parametrize("preset", list(reference_run.PRESETS))
def test_controller_reproduces_the_reference_run(reference, preset):
    ticks = reference_run.PRESETS[preset]
    now = reference_run.run(preset, ticks)
    for s in reference_run.SIGNALS:
        ref = reference[f"{preset}/{s}"]
        got = now[s]
        assert got.shape == ref.shape, (preset, s)
        # NaN where the reference has NaN (e.g. T_p when its estimator is off), nowhere else
        assert np.array_equal(np.isnan(got), np.isnan(ref)), (preset, s)
        r, g = np.nan_to_num(ref), np.nan_to_num(got)
        tol = LOOSER.get(s, 1e-9 * max(1.0, float(np.abs(r).max())))
        err = float(np.abs(g - r).max())
        assert err <= tol, f"{preset}/{s}: max deviation {err:.3e} > {tol:.1e}"


def test_reference_covers_the_walk(reference):
    """The recorded default run walks the whole plan (COM 0.20 m on, 4 landings felt),
    every QP solved."""
    com = reference["default/com_meas"]
    assert com.shape == (3201, 3)
    assert abs(com[-1, 0] - 0.20) < 2e-3 and abs(com[-1, 1]) < 2e-3
    assert np.count_nonzero(reference["default/touchdown"]) == 4
    assert np.all(reference["default/qp_status"] == 1.0)
    assert np.all(reference["paper/qp_status"] == 1.0)
