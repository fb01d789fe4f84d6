"""The controller's reference run: its outputs on the benchmark plan, recorded once.

The run is the one ``softsole bench`` times (``walking_control.bench_cli``): the paper's
footstep plan (``FootstepPlan.paper()``) in closed loop against the kinematic
spring-sole test plant (``walking_control.kinematic_plant``), for the "default" and the
"paper" controller presets, with the whole-body QP solved tightly (ProxSuite
``eps_abs = 1e-12``) so that the recorded commands are the QP's minimizer to ~1e-12 and
not an artefact of a solver's stopping rule.

Recorded per tick (``SIGNALS``): the joint commands and everything the blocks hand on —
the WPG references, the observer's estimates, the ZMP-COM command, the distribution's
targets, the admittance offsets and rates, the foot targets and the QP's task errors and
residuals. Not recorded: block timings and the QP's iteration count (how, not what).

Write the file (``tests/data/controller_reference.npz``)::

    .venv/bin/python tests/reference_run.py

``tests/test_reference_run.py`` reruns the controller and compares.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

REFERENCE = Path(__file__).resolve().parent / "data" / "controller_reference.npz"
#: preset -> ticks recorded (0 = the whole plan). The "paper" preset's closed loop is
#: unstable on this plant (its k_f law, docs/stabilizer.md §4; data/controllers/paper.toml):
#: a 1e-12 change of the QP's tolerance grows ×2 per tick from tick ~350 on (measured:
#: 1e-10 rad of joint command at tick 357, 6e-6 rad at tick 372), so it is compared over
#: the first 340 ticks (1.7 s), where the runs agree to ~1e-10.
PRESETS = {"default": 0, "paper": 340}
#: the reference QP tolerance (ProxSuite eps_abs)
EPS_ABS = 1e-12
SIGNALS = (
    "q_cmd",
    "com_ref",
    "comd_ref",
    "com_target",
    "com_meas",
    "comd_meas",
    "com_cmd",
    "zmp_ref",
    "zmp_cmd",
    "zmp_dist",
    "zmp_meas",
    "zmp_integral",
    "fz_ref_right",
    "fz_ref_left",
    "fz_meas_right",
    "fz_meas_left",
    "cop_ref_right",
    "cop_ref_left",
    "cop_meas_right",
    "cop_meas_left",
    "mu_ref_right",
    "mu_ref_left",
    "mu_meas_right",
    "mu_meas_left",
    "offset_right",
    "offset_left",
    "adm_rate_right",
    "adm_rate_left",
    "adm_clamp_right",
    "adm_clamp_left",
    "foot_ref_right",
    "foot_ref_left",
    "foot_target_right",
    "foot_target_left",
    "qp_com_err",
    "qp_right_err",
    "qp_left_err",
    "qp_res_com",
    "qp_res_right",
    "qp_res_left",
    "qp_res_upright",
    "qp_status",
    "anchor_weight_right",
    "anchor_right",
    "anchor_left",
    "touchdown",
    "tp_est",
)


def run(preset: str, ticks: int = 0) -> dict:
    """Run the benchmark plan with the preset (tight QP); returns signal -> (n, ...) array."""
    from sole_fem.model import SoleModel
    from walking_control.config import controller_preset
    from walking_control.controller import Controller
    from walking_control.kinematic_plant import KinematicPlant
    from walking_control.wpg import FootstepPlan

    cfg, _ = controller_preset(preset)
    cfg = dataclasses.replace(cfg, wbc=dataclasses.replace(cfg.wbc, eps_abs=EPS_ABS, max_iter=1000))
    sole = SoleModel.default()
    ctrl = Controller(FootstepPlan.paper(), sole, "closed_loop", cfg)
    plant = KinematicPlant(ctrl.model, sole)
    n = ticks or int(math.floor(ctrl.duration / ctrl.dt + 1e-9)) + 1
    for k in range(n):
        t = k * ctrl.dt
        ctrl.step(plant.sensors(ctrl.q_command, t), t)
    log = ctrl.log
    return {s: np.asarray(log[s], dtype=float) for s in SIGNALS}


def main() -> int:
    arrays = {}
    for preset, ticks in PRESETS.items():
        for s, a in run(preset, ticks).items():
            arrays[f"{preset}/{s}"] = a
    REFERENCE.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=REFERENCE.parent, suffix=".npz")
    os.close(fd)
    try:
        np.savez_compressed(tmp, **arrays)
        os.chmod(tmp, 0o644)
        os.replace(tmp, REFERENCE)
    except BaseException:
        os.unlink(tmp)
        raise
    print(f"wrote {REFERENCE} ({REFERENCE.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    sys.exit(main())
