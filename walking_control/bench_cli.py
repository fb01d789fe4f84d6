"""``softsole bench``: time the walking controller's step, every block included.

The tick sequence is the paper's plan (``FootstepPlan.paper()``, 14 s + hold) driven by
the *kinematic spring-sole test plant* (``walking_control.kinematic_plant``): sensors
synthesized each tick from the commanded configuration with the static LIPM wrench
split between linear soles. The plant's own time is not counted.

Reported: the wall time of ``Controller.step`` per tick (median, p99, mean, max, µs),
its CPU time (``controller_step_cpu_us``, thread CPU clock: what the step costs when the
machine is shared and the wall clock includes waiting for a core),
the per-block split from the controller's log (``time_<block>_us``: WPG sample, observer,
ZMP-COM tracking, distribution, admittance, whole-body QP, logging), and how often the
QP's box was active (ProxSuite called; otherwise the step is the Cholesky minimizer,
``walking_control.wbc``). ``--controller`` picks the preset ("default", "paper") or a
.toml configuration. ``--json`` prints one JSON object with at least
``{"controller_step_us": {"median", "p99"}, "blocks_us": {...}}``.

``--replay`` also times a second, fresh controller fed the readings the first run
recorded, back to back with nothing between its ticks (``replay_step_us``): the step
without the caches the plant's own work evicts between two ticks. Its commands are the
first run's (the controller is deterministic; checked, ``replay_max_command_diff``).
"""

from __future__ import annotations

import json

BENCH_PLANT = "kinematic spring-sole test plant (walking_control.kinematic_plant, not a simulation)"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "bench",
        help="time the controller step (all blocks, QP included) on the paper's plan",
        description="Run the walking controller on the paper's footstep plan against the "
        "kinematic spring-sole test plant and report the wall time per controller step "
        "(median, p99) and per block.",
    )
    p.add_argument(
        "--ticks", type=int, default=0, help="number of 5 ms ticks to time (default 0 = the whole plan, 3201 ticks)"
    )
    p.add_argument(
        "--mode",
        default="closed_loop",
        choices=("closed_loop", "open_loop", "rigid"),
        help="controller mode (default closed_loop, the paper's)",
    )
    p.add_argument(
        "--controller",
        default="default",
        help="controller preset (default, paper) or a .toml configuration (default: default)",
    )
    p.add_argument(
        "--replay",
        action="store_true",
        help="also time a fresh controller replaying the recorded readings with no plant between ticks",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)


def _stats(values) -> dict:
    import numpy as np

    a = np.asarray(values, dtype=float)
    return {
        "median": float(np.median(a)),
        "p99": float(np.percentile(a, 99)),
        "mean": float(a.mean()),
        "max": float(a.max()),
    }


def bench_controller(
    ticks: int = 0, mode: str = "closed_loop", progress: bool = False, controller="default", replay: bool = False
) -> dict:
    """Run the bench (see module docstring); returns the figures as a dict.
    controller: a preset name, a .toml path or a ``ControllerConfig``
    (``walking_control.config.controller_preset``); replay: also the replayed run's."""
    import math
    import time

    import numpy as np
    from tqdm import tqdm

    from sole_fem.model import SoleModel
    from walking_control.config import controller_preset
    from walking_control.controller import BLOCKS, Controller
    from walking_control.kinematic_plant import KinematicPlant
    from walking_control.wpg import FootstepPlan

    if isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 0:
        raise ValueError(f"--ticks must be an integer >= 0 (0 = the whole plan), got {ticks!r}")
    cfg, preset = controller_preset(controller)
    sole = SoleModel.default()
    ctrl = Controller(FootstepPlan.paper(), sole, mode, cfg)
    plant = KinematicPlant(ctrl.model, sole)
    n = ticks or int(math.floor(ctrl.duration / ctrl.dt + 1e-9)) + 1
    step_us = np.empty(n)
    cpu_us = np.empty(n)
    readings, commands = [], []
    for k in tqdm(range(n), disable=not progress, unit="tick", desc="softsole bench", leave=False):
        t = k * ctrl.dt
        s = plant.sensors(ctrl.q_command, t)
        c0 = time.thread_time_ns()
        t0 = time.perf_counter()
        q = ctrl.step(s, t)
        step_us[k] = (time.perf_counter() - t0) * 1e6
        cpu_us[k] = (time.thread_time_ns() - c0) * 1e-3
        if replay:
            readings.append(s)
            commands.append(q)
    log = ctrl.log
    replayed = None
    if replay:
        again = Controller(FootstepPlan.paper(), sole, mode, cfg)
        replay_us = np.empty(n)
        diff = 0.0
        for k in tqdm(range(n), disable=not progress, unit="tick", desc="softsole bench (replay)", leave=False):
            t0 = time.perf_counter()
            q = again.step(readings[k], k * ctrl.dt)
            replay_us[k] = (time.perf_counter() - t0) * 1e6
            diff = max(diff, float(np.max(np.abs(q - commands[k]))))
        replayed = {"step_us": _stats(replay_us), "max_command_diff": diff}
    replan = log["touchdown"] != 0  # ticks at which a touchdown rebuilt the walk
    return {
        "controller_step_us": _stats(step_us),
        "controller_step_cpu_us": _stats(cpu_us),
        "replan_step_us": _stats(step_us[replan]) if replan.any() else None,
        "replans": int(replan.sum()),
        "blocks_us": {b: _stats(log[f"time_{b}_us"]) for b in BLOCKS},
        "qp_iterations": _stats(log["qp_iter"]),
        "qp_box_active_ticks": int(np.count_nonzero(log["qp_box_active"])),
        "ticks": n,
        "mode": mode,
        "controller": preset,
        "plant": BENCH_PLANT,
        "aim_us": {"median": 150.0, "p99": 400.0},
        **(
            {"replay_step_us": replayed["step_us"], "replay_max_command_diff": replayed["max_command_diff"]}
            if replayed
            else {}
        ),
    }


def format_report(r: dict) -> str:
    s = r["controller_step_us"]
    lines = [
        f"controller step ({r['mode']}, controller {r['controller']}, {r['ticks']} ticks, {r['plant']}):",
        f"  median {s['median']:8.1f} us   p99 {s['p99']:8.1f} us   mean {s['mean']:8.1f} us   "
        f"max {s['max']:8.1f} us   (aim: median <= {r['aim_us']['median']:.0f}, "
        f"p99 <= {r['aim_us']['p99']:.0f})",
        f"  CPU time: median {r['controller_step_cpu_us']['median']:8.1f} us   "
        f"p99 {r['controller_step_cpu_us']['p99']:8.1f} us",
        "per block (wall, median / p99, us):",
    ]
    for b, v in r["blocks_us"].items():
        lines.append(f"  {b:13s} {v['median']:8.1f} / {v['p99']:8.1f}")
    q = r["qp_iterations"]
    lines.append(
        f"QP: box active (ProxSuite called) at {r['qp_box_active_ticks']} of {r['ticks']} "
        f"ticks, iterations there max {q['max']:.0f} (elsewhere the Cholesky minimizer)"
    )
    if r.get("replan_step_us"):
        p = r["replan_step_us"]
        lines.append(
            f"ticks with a replan (touchdown): {r['replans']}, median {p['median']:.1f} us, max {p['max']:.1f} us"
        )
    if "replay_step_us" in r:
        p = r["replay_step_us"]
        lines.append(
            f"replayed readings, no plant between ticks: median {p['median']:.1f} us, p99 {p['p99']:.1f} us "
            f"(commands equal to {r['replay_max_command_diff']:.1e} rad)"
        )
    return "\n".join(lines)


def _run(args) -> int:
    r = bench_controller(args.ticks, args.mode, progress=not args.json, controller=args.controller, replay=args.replay)
    print(json.dumps(r, indent=2) if args.json else format_report(r))
    return 0
