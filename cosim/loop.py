"""The co-simulation loop: the walking controller against the Exudyn robot, at 200 Hz.

``run_scenario(scenario, mode, sole, seed, out_dir=None, progress=True)``:

1. builds the plan, terrain, sole model and sensor noise of the scenario
   (``cosim.scenario``), the simulated robot (``cosim.simulation.Simulation``)
   and the controller (``walking_control.controller.Controller``);
2. resets the robot standing in half-sitting on the terrain;
3. every ``control_period`` (5 ms): reads the sensors, gives them — and only
   them — to ``Controller.step``, whose joint command becomes the servo targets
   for the next 5 ms of physics (``Simulation.advance``);
4. stops at the plan's end plus ``settle_time``, or when the pelvis falls below
   ``fall_height`` (the *harness* watches the ground truth for that; the
   controller never sees it), or if the controller or simulator raises (the
   error is recorded, not hidden);
5. computes the metrics (``cosim.metrics``), and if ``out_dir`` is given writes
   ``log.npz``, ``log.csv``, ``summary.json`` and the figures there.

Before any physics step every input is checked (``ValueError`` /
``sole_fem.errors.InputError``): the arguments, the scenario's plan, terrain, sole
model, noise and servos (built first), the controller (it refuses a plan beyond leg
reach) and the simulator (built, not yet stepped), the timing (``cosim.scenario.check_run_timing``:
control period = the controller's tick, a multiple of the simulator's step), the
memory the log will need (``RUN_BYTES_PER_TICK``) and the output folder
(``cosim.run_folder.RunFolder``: writable, not holding another run unless
``overwrite``). The folder's ``run.json`` says ``running`` from then on and
``complete``, ``interrupted`` or ``error`` at the end; ``summary.json`` carries the
same ``status``.

Stopping: ``stop`` (a callable, e.g. a ``cosim.stop_signals.StopSignals``) is polled
after every tick; when it returns True the walk stops there, the log and metrics up
to that tick are written (no figures) and the status is ``interrupted``. Without a
``stop``, ``run_scenario`` itself turns SIGINT / SIGTERM into that stop (main thread
only) and, once the outputs are written, raises ``KeyboardInterrupt`` (SIGINT) or
``SystemExit(143)`` (SIGTERM). An exception in the loop stops the walk with status
``error`` (the log up to the failure is written; ``RunResult.exception`` keeps it).

Timing: ``wall_time_s`` covers the loop only (physics + controller + sensor and
ground-truth reads, not the set-up, logs or plots); ``rtf`` = simulated / wall
seconds; the summary's ``wall_split_s`` says where the loop's time went.

Row alignment: row k of every logged signal is tick k — the sensors read at
t_k, the ground truth at t_k (same instant), and the controller's output for
that tick.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cosim import metrics as metrics_mod
from cosim.logs import stack_rows
from cosim.run_result import RunResult, sensor_row, truth_row, write_outputs
from cosim.scenario import MODES, SOLE_KINDS, Scenario, check_run_timing, load_scenario
from sole_fem.errors import InputError, SolverError
from sole_fem.resources import check_memory

if TYPE_CHECKING:
    from walking_control.controller import Controller

__all__ = ["run_scenario", "RunResult", "truth_row", "write_outputs", "RUN_BYTES_PER_TICK"]


def run_scenario(
    scenario: Scenario | str | Path,
    mode: str = "closed_loop",
    sole: str | None = None,
    seed: int = 0,
    out_dir=None,
    progress: bool = True,
    plots: bool = True,
    controller_config=None,
    vtk_every: int = 0,
    ffrf_patches=None,
    overwrite: bool = False,
    stop=None,
    terrain_seed: int | None = None,
    perturbation=None,
    controller="default",
    faults=(),
    on_tick=None,
) -> RunResult:
    """Co-simulate one walk (see module docstring) and return its ``RunResult``.

    ``sole`` defaults to the scenario's sole; ``seed`` seeds the sensor noise
    (the terrain has its own seed in the scenario file). ``vtk_every`` > 0 (with
    ``sole="ffrf"`` or ``"modal"`` and an ``out_dir``): write the deformed soles every that many
    ticks to ``<out_dir>/vtk/`` (``<foot>_sole_<tick>.vtu`` and ``soles.pvd``, which
    ParaView plays as a time series). ``ffrf_patches`` (px, py): the flexible sole's
    contact-patch grid (see ``cosim.simulation.Simulation``). ``overwrite``: replace
    a run already in ``out_dir`` (its files are removed first). ``stop``: a callable
    polled after every tick (see the module docstring). ``terrain_seed``
    replaces the scenario's ``[terrain] seed`` (other stones, nothing else);
    ``perturbation``: a ``cosim.perturbation.Perturbation`` (push, model errors,
    sensor bias; default none). The summary records ``noise_seed``,
    ``terrain_seed`` and the perturbation's changes. ``controller``: a preset name
    ("default", "paper"), a TOML file or a ``ControllerConfig``
    (``walking_control.config.controller_preset``; ``controller_config``, if given, wins;
    the perturbation's ``tp_scale`` applies to it). ``faults``: ``cosim.faults.Fault``
    list injected into the sensor readings the controller sees (``cosim.faults``).
    ``on_tick(sim, k)``, if given, is called after every tick's physics (measurements;
    its time is loop time).
    """
    from cosim.perturbation import Perturbation

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if terrain_seed is not None:
        sc = sc.with_terrain_seed(terrain_seed)
    pert = Perturbation() if perturbation is None else perturbation
    if not isinstance(pert, Perturbation):
        raise ValueError(f"perturbation must be a cosim.perturbation.Perturbation, got {type(pert).__name__}")
    sc = pert.apply_to_scenario(sc)
    if mode not in MODES:
        raise ValueError(f"mode {mode!r} is unknown; allowed: {', '.join(MODES)}")
    sole = sc.sole if sole is None else sole
    if sole not in SOLE_KINDS:
        raise ValueError(f"sole {sole!r} is unknown; allowed: {', '.join(SOLE_KINDS)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed {seed!r} is invalid; allowed: an integer >= 0")
    seed = int(seed)
    if isinstance(vtk_every, bool) or not isinstance(vtk_every, (int, np.integer)) or vtk_every < 0:
        raise ValueError(f"vtk_every {vtk_every!r} is invalid; allowed: an integer >= 0 (ticks)")
    if vtk_every and (sole not in ("ffrf", "modal") or out_dir is None):
        raise ValueError(
            "vtk_every needs sole='ffrf' or 'modal' (only the flexible soles have a "
            "deforming mesh) and an out_dir to write to"
        )
    vtk_dir = Path(out_dir) / "vtk" if vtk_every else None
    vtk_entries = []
    vtk_time = 0.0
    from cosim.run_folder import RunFolder
    from cosim.stop_signals import StopSignals

    if out_dir is not None:
        RunFolder.check(out_dir, overwrite=overwrite)

    from tqdm import tqdm

    from cosim.sim_flexible import patch_grid
    from cosim.simulation import DEFAULT_STEP, FLEXIBLE_SOLES, Simulation
    from walking_control.controller import Controller
    from walking_control.robot_model import half_sitting_joints

    if ffrf_patches is not None:
        if sole not in FLEXIBLE_SOLES:
            raise InputError(f"ffrf_patches is for sole='ffrf' or 'modal', not {sole!r}")
        ffrf_patches = patch_grid(ffrf_patches)
    plan = sc.build_plan()
    terrain = sc.build_terrain()
    sole_model = sc.build_sole_model()
    noise = sc.build_noise()
    servo_gains = sc.build_servo_gains()
    from cosim.faults import FaultInjector
    from walking_control.config import controller_preset

    cfg, controller_name = controller_preset(controller if controller_config is None else controller_config)
    cfg = pert.controller_config(cfg)  # T_p scaled when the perturbation says so
    injector = FaultInjector(faults)
    # the online pattern may end the walk later than planned (late landings): the
    # checks take every allowed wait into account
    slack = len(plan.steps) * cfg.wpg.max_wait + 1.0 if (cfg.wpg.online and mode == "closed_loop") else 0.0
    ticks = check_run_timing(sc, cfg.controller.dt, DEFAULT_STEP, float(plan.duration) + slack)
    check_memory(
        ticks * RUN_BYTES_PER_TICK,
        f"{sc._where()}: a walk of {ticks} ticks",
        "fewer or shorter steps, or [run] max_time",
    )
    ctrl = Controller(plan, sole_model, mode, cfg)  # refuses a plan beyond reach
    _check_fall_height(sc, ctrl)
    sim = Simulation(
        sole=sole,
        terrain=terrain,
        sole_model=sole_model,
        noise=noise,
        seed=seed,
        servo_gains=servo_gains,
        ffrf_patches=ffrf_patches,  # checks; no physics step yet
        push=pert.push(plan),
        payload=pert.payload,
        sole_stiffness_scale=pert.sole_stiffness_scale,
    )
    folder = None
    if out_dir is not None:
        folder = RunFolder.create(
            out_dir,
            "walk",
            overwrite=overwrite,
            inputs={
                "scenario": sc.name,
                "scenario_path": str(sc.path) if sc.path else None,
                "scenario_digest": sc.digest(),
                "mode": mode,
                "sole": sole,
                "seed": seed,
                "controller": controller_name,
                "faults": [f.to_dict() for f in injector.faults],
                "control_period_s": sc.control_period,
                "vtk_every": vtk_every,
                "ffrf_patches": list(ffrf_patches) if ffrf_patches is not None else None,
                "terrain_seed": sc.terrain_seed,
                "perturbation": pert.changes(),
            },
        )
        if vtk_dir is not None:
            folder.subdir("vtk")
    sim.reset(half_sitting_joints())

    dt = sc.control_period
    plan_end = float(ctrl.duration)
    # the online pattern moves the end with early / late landings: stop at the walk's
    # current end plus the settle time, within the plan's end plus every allowed wait
    slack = len(plan.steps) * ctrl.config.wpg.max_wait + 1.0 if ctrl.online else 0.0
    t_cap = plan_end + sc.settle_time + slack
    if sc.max_time is not None:
        t_cap = min(t_cap, sc.max_time)
    n_ticks = int(math.ceil(t_cap / dt - 1e-9))

    sensor_rows, truth_rows = [], []
    error = ""
    exception = None
    interrupted = False
    own_stop = StopSignals() if stop is None else None  # SIGINT / SIGTERM -> stop after the tick
    stop = own_stop if stop is None else stop
    fell_early = False
    t0_sim = None
    wall0 = time.perf_counter()
    bar = tqdm(
        total=n_ticks, unit="tick", disable=not progress, leave=False, desc=f"{sc.name} {mode} {sole}", mininterval=0.5
    )
    split = {"sensors": 0.0, "ground_truth": 0.0, "controller": 0.0, "physics": 0.0}
    clock = time.perf_counter
    if own_stop is not None:
        own_stop.__enter__()
    try:
        for k in range(n_ticks):
            c0 = clock()
            s = injector.apply(sim.read_sensors())
            if vtk_dir is not None and k % vtk_every == 0:
                for j, f in enumerate(sim.write_sole_vtk(vtk_dir, k)):
                    vtk_entries.append((float(s.t), Path(f).name, j))
                vtk_time += clock() - c0  # the files are not loop time
                c0 = clock()
            c1 = clock()
            gt = sim.ground_truth()
            c2 = clock()
            if t0_sim is None:
                t0_sim = float(s.t)
            q_cmd = ctrl.step(s, s.t)
            c3 = clock()
            sensor_rows.append(sensor_row(s))
            truth_rows.append(truth_row(gt))
            c4 = clock()
            sim.advance(np.asarray(q_cmd, float), dt)
            if on_tick is not None:
                on_tick(sim, k)
            c5 = clock()
            split["sensors"] += c1 - c0
            split["ground_truth"] += c2 - c1 + c4 - c3
            split["controller"] += c3 - c2
            split["physics"] += c5 - c4
            bar.update(1)
            if float(np.asarray(truth_rows[-1]["pelvis_pos"])[2]) < sc.fall_height:
                fell_early = True
                break
            if stop():
                interrupted = True
                break
            if (k + 1) * dt >= ctrl.duration + sc.settle_time - 1e-9:
                break
    except Exception as exc:  # recorded in the result and summary, not hidden
        error = f"{type(exc).__name__}: {exc}"
        exception = exc
    finally:
        bar.close()
        if own_stop is not None:
            own_stop.__exit__(None, None, None)
    wall = time.perf_counter() - wall0 - vtk_time
    if vtk_entries:
        from cosim.ffrf_sole import write_pvd

        assert vtk_dir is not None  # entries are written only with a vtk folder
        write_pvd(vtk_dir / "soles.pvd", vtk_entries)

    truth = stack_rows(truth_rows)
    sensors = stack_rows(sensor_rows)
    clog = ctrl.log
    n = len(truth_rows)
    # Align the controller log to the ticks that have ground truth.
    clog = {k: v[:n] for k, v in clog.items() if len(v) >= n}
    if n == 0:
        if folder is not None:
            folder.finish("error", error=error)
        raise SolverError(f"the run stopped before its first tick: {error}") from exception
    sim_time = n * dt
    t_final = t0_sim + sim_time
    walk_end = float(ctrl.duration)
    reached_end = sim_time + 1e-9 >= walk_end
    safe_stop = bool(ctrl.live.stopped)
    plan_completed = (not error) and reached_end and ctrl.finished(t_final) and not safe_stop
    m = metrics_mod.compute_metrics(
        truth,
        clog,
        final_com_ref=np.asarray(ctrl.final_com_ref, float),
        plan_completed=plan_completed,
        wall_time_s=wall,
        fall_height=sc.fall_height,
        final_com_tolerance=sc.final_com_tolerance,
        sim_time_s=sim_time,
    )
    for key, value in metrics_mod.walk_metrics(
        truth, clog, plan, ctrl.events, dt=dt, fz0=float(sole_model.fz0)
    ).items():
        setattr(m, key, value)
    if safe_stop and "safe stop" not in m.failure:
        m.failure = "; ".join(x for x in (m.failure, "safe stop") if x)
    if error:
        m.failure = "; ".join(x for x in (f"error: {error}", m.failure) if x)
        m.success = False
    log = {f"truth.{k}": v for k, v in truth.items()}
    log.update({f"ctrl.{k}": v for k, v in clog.items()})
    log.update({f"sensors.{k}": v for k, v in sensors.items()})
    info = {
        "terrain": sc.terrain_kind,
        "noise_seed": seed,
        "terrain_seed": sc.terrain_seed,
        "perturbation": pert.changes(),
        "push_impulse_applied_Ns": [round(float(v), 9) for v in sim.push_impulse_applied],
        "plan_duration_s": plan_end,
        "walk_duration_s": walk_end,
        "safe_stop": safe_stop,
        "controller": controller_name,
        "faults": [f.to_dict() for f in injector.faults],
        "settle_time_s": sc.settle_time,
        "control_period_s": dt,
        "stopped_by_fall": fell_early,
        "fall_height_m": sc.fall_height,
        "mass_kg": float(sim.mass),
        "physics_step_s": sim.step_size,
        "servo": dict(sc.servo),
        "ffrf_patches": list(sim.ffrf[0].patches) if sim.ffrf is not None else None,
        "wall_split_s": {k: round(v, 3) for k, v in split.items()},
        "landings": [ld.to_dict() for ld in ctrl.landings],
        "events": ctrl.events,
    }
    info["scenario_digest"] = sc.digest()
    if interrupted:
        m.failure = "; ".join(x for x in ("interrupted", m.failure) if x)
        m.success = False
    result = RunResult(
        sc.name,
        mode,
        sole,
        seed,
        m,
        log,
        error=error,
        n_ticks=n,
        info=info,
        status="error" if error else ("interrupted" if interrupted else "complete"),
        exception=exception,
    )
    if out_dir is not None:
        write_outputs(result, out_dir, terrain=terrain, plots=plots and not interrupted)
        assert folder is not None  # created with out_dir
        folder.finish(result.status, error=error)
    if own_stop is not None and own_stop():
        own_stop.reraise()
    return result


#: Memory one control tick of a walk needs until its outputs are written (log rows,
#: stacked arrays, the CSV text), bytes: 34 kB measured on paper_flat with the bed sole
#: (``benchmarks/bench_run_memory.py``), 38 kB with the modal sole (its walk the same way,
#: 2 s against 10 s: the log's 2 x 93 modal coordinates per tick), planned with some margin.
RUN_BYTES_PER_TICK = 40_000


def _check_fall_height(sc: Scenario, ctrl: Controller) -> None:
    """``[run] fall_height`` must lie below the pelvis in the starting posture."""
    z0 = float(np.asarray(ctrl.q0)[2]) + float(ctrl.h_sole)
    if sc.fall_height >= z0 - 0.05:
        raise InputError(
            f"{sc._where()}: [run] fall_height = {sc.fall_height:g} m is not below the "
            f"pelvis height in half-sitting ({z0:.3f} m) by 5 cm; allowed: at most "
            f"{z0 - 0.05:.3f} m (else the walk counts as fallen at once)"
        )
