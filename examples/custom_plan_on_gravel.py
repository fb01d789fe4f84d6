"""A footstep plan of your own, co-simulated on gravel through the Python API, with the
paper's Fig. 8 plots.

Run:   python examples/custom_plan_on_gravel.py [--out DIR] [--seed N] [--short]

The pieces, as ``softsole walk`` assembles them (``cosim.loop.run_scenario``), but
written out so you can change any of them:

  plan        walking_control.wpg.FootstepPlan: your footsteps (side, x, y, yaw), timing
  terrain     sole_fem.ground.GravelGround: 10-20 mm stones, seeded
  sole model  sole_fem.model.SoleModel: the paper's foam (data/soles/default.json)
  robot       cosim.simulation.Simulation: Exudyn robot + bed soles + terrain + sensors
  controller  walking_control.controller.Controller: the paper's closed loop at 200 Hz

Every 5 ms the controller sees only the sensors (encoders, IMU, ankle F/T) and returns
joint commands; the simulator's ground truth is logged for the metrics and the plots.
Writes ``fig8_zmp_com_x.png``, ``fig8_zmp_com_y.png``, ``fig8_grf.png``, ``fig8_cop.png``
and ``metrics.json``, and checks: the robot did not fall, completed the plan and ended
with its COM within 5 cm of the plan's final COM, and every figure was written.

``--short`` (or SOFTSOLE_EXAMPLE_SHORT=1): two steps with short phases, for the tests.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np


def make_plan(short: bool):
    """Your footsteps: sole-frame poses (x, y, yaw) on the ground, m and rad, sides
    alternating. Here: a walk that turns left by 0.1 rad per step (short: two straight
    steps)."""
    from walking_control.wpg import Footstep, FootstepPlan

    if short:
        steps = [Footstep("right", 0.05, -0.085), Footstep("left", 0.05, 0.085)]
        return FootstepPlan(steps, ssp=0.8, dsp=1.0, initial_dsp=1.0, final_dsp=1.0, initial_hold=0.5, final_hold=0.5)
    steps, yaw, x, y = [], 0.0, 0.0, 0.0
    for k in range(6):
        side = "right" if k % 2 == 0 else "left"
        yaw += 0.1 if side == "left" else 0.0  # the left foot turns, the right one follows
        x, y = x + 0.05 * math.cos(yaw), y + 0.05 * math.sin(yaw)
        off = -0.085 if side == "right" else 0.085  # half the step width, to the foot's side
        steps.append(Footstep(side, x - off * math.sin(yaw), y + off * math.cos(yaw), yaw))
    return FootstepPlan(steps, ssp=1.0, dsp=1.5)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/examples/custom_plan_on_gravel")
    ap.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    ap.add_argument("--short", action="store_true", default=os.environ.get("SOFTSOLE_EXAMPLE_SHORT") == "1")
    args = ap.parse_args(argv)

    from cosim.loop import truth_row
    from cosim.metrics import compute_metrics
    from cosim.plots import plot_fig8
    from cosim.sensors_sim import make_noise
    from cosim.simulation import Simulation
    from sole_fem.ground import GravelGround
    from sole_fem.model import SoleModel
    from walking_control.controller import Controller
    from walking_control.robot_model import half_sitting_joints

    plan = make_plan(args.short)
    terrain = GravelGround(seed=1, d_min=0.010, d_max=0.020, extent=(-0.35, 0.6, -0.35, 0.45))
    sole = SoleModel.default()
    sim = Simulation(sole="bed", terrain=terrain, sole_model=sole, noise=make_noise("default"), seed=args.seed)
    ctrl = Controller(plan, sole, "closed_loop")
    sim.reset(half_sitting_joints())  # stands, settles, then t = 0

    dt, settle = 0.005, 1.0
    n_ticks = int(math.ceil((plan.duration + settle) / dt))
    truth, fell = [], False
    wall0 = time.perf_counter()
    for _ in range(n_ticks):
        s = sim.read_sensors()  # what the robot measures: all the controller gets
        truth.append(truth_row(sim.ground_truth()))  # what really happens: for logs only
        q_cmd = ctrl.step(s, s.t)
        sim.advance(np.asarray(q_cmd, float), dt)
        if truth[-1]["pelvis_pos"][2] < 0.5:  # the pelvis fell below 0.5 m
            fell = True
            break
    wall = time.perf_counter() - wall0
    sim.close()

    T = {k: np.asarray([r[k] for r in truth]) for k in truth[0]}
    C = {k: np.asarray(v)[: len(truth)] for k, v in ctrl.log.items()}
    m = compute_metrics(T, C, final_com_ref=plan.final_com(), plan_completed=not fell, wall_time_s=wall)
    log = {**{f"truth.{k}": v for k, v in T.items()}, **{f"ctrl.{k}": v for k, v in C.items()}}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = plot_fig8(log, out, title="custom plan on gravel, closed loop")
    (out / "metrics.json").write_text(json.dumps(m.to_dict(), indent=2, default=float))
    print(
        f"{len(truth)} ticks ({len(truth) * dt:.1f} s simulated) in {wall:.1f} s: success {m.success}, "
        f"COM RMS {100 * m.com_rms_error_m:.2f} cm, ZMP RMS {100 * m.zmp_rms_error_m:.2f} cm"
    )
    print("wrote", ", ".join(p.name for p in files), "and metrics.json in", out)

    errors = []
    if fell or not m.success:
        errors.append(f"the walk did not succeed: {m.failure or 'fell'}")
    final = np.asarray(T["com"][-1][:2]) - plan.final_com()
    if np.hypot(*final) > 0.05:
        errors.append(f"final COM {100 * np.hypot(*final):.1f} cm from the plan's end (bound 5 cm)")
    if not all(p.exists() and p.stat().st_size > 0 for p in files) or len(files) != 4:
        errors.append("a Fig. 8 PNG is missing")
    for e in errors:
        print("CHECK FAILED:", e, file=sys.stderr)
    if not errors:
        print("checks passed: walked the plan, final COM within 5 cm, four Fig. 8 PNGs")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
