"""Scenario files: what to walk, on what, with which sole, for how long.

A scenario is a TOML file in ``data/scenarios/`` (or anywhere, given by path).
It is validated when loaded; every mistake raises a ``ValueError``
(``sole_fem.errors.InputError``) that names the file, the ``[section] key`` and what
is allowed. Every number has a physical range (given below as ``in [lo, hi]``);
``check_run_timing`` adds the checks that need the controller and the simulator
(``cosim.loop.run_scenario`` calls it before any physics step). Schema (units in
brackets)::

    name = "paper_flat"                # must match the file stem
    description = "free text"

    [plan]                             # the footstep plan (walking_control.wpg)
    preset = "paper"                   # FootstepPlan.paper(): 4 steps over 0.20 m
    # ... or, instead of preset, the arguments of FootstepPlan.from_steps:
    # n_steps = 8                      # [-], in [1, 1000]
    # step_length = 0.05               # [m], forward length of one step; a negative
    #                                  #   length walks backwards (the WPG limits a
    #                                  #   step to the leg reach, 0.35 m either way)
    # step_width = 0.17                # [m], lateral distance between the feet (WPG: [0.10, 0.35])
    # turn = 0.0                       # [rad] yaw change per step, in [-0.785, 0.785]
    # ssp = 1.0                        # [s] single-support duration, in [0.2, 10]
    # dsp = 2.0                        # [s] double-support duration, in [0.1, 10]
    # initial_dsp, final_dsp           # [s] first / last weight transfer (default dsp), in [0.1, 10]
    # initial_hold, final_hold         # [s] standing before / after (default 1 s), in [0, 60]
    # step_height = 0.04               # [m] swing apex (WPG: <= 0.2); com_height = 0.78 [m], in [0.3, 1.5]

    [terrain]
    kind = "flat" | "gravel" | "plank_to_gravel"
    seed = 0                           # [-] gravel packing seed, >= 0
    stone_min = 0.010                  # [m] smallest stone diameter (GravelGround d_min), in [0.001, 0.1]
    stone_max = 0.020                  # [m] largest stone diameter (GravelGround d_max), in [0.001, 0.1]
    packing = 0.6                      # [-] covered area fraction, in [0.05, 0.8]
    relief = 0.004                     # [m] spread of the stone tops, in [0, 0.05]
    z = 0.0                            # [m] height of the highest stone tops / flat ground, in [-1, 1]
    x_min = -0.35                      # [m] gravel patch x_min, x_max, y_min, y_max, in [-5, 5]
    plank_length = 0.50                # [m] plank_to_gravel: plank over [x_min, x_min + length], in (0, 10]
    plank_height = 0.0                 # [m] plank_to_gravel: top of the plank, in [-1, 1]
    width = 0.6                        # [m] plank_to_gravel: width of plank and gravel, in (0, 4]
    # (see TERRAIN_KEYS for the keys of each kind); the patch covers at most
    # MAX_TERRAIN_AREA = 1.5 m² (the simulator samples it on a 0.5 mm grid)

    [sole]
    kind = "bed" | "rigid" | "ffrf" | "modal"  # default simulated sole (``--sole`` overrides)
    model = "default"                  # "default" = SoleModel.default(), or a JSON path

    [noise]
    preset = "default" | "none"        # sensor noise of the simulated sensors
    # further keys override fields of the simulator's noise dataclass
    # (cosim.sensors_sim.SensorNoise): standard deviations >= 0, biases a number or
    # 3 numbers; NOISE_LIMITS bounds each (e.g. ft_force_std <= 100 N)

    [servo]                            # joint servos (cosim.servos.ServoGains)
    velocity_feedforward = false       # feed the target velocity to the D term
    torque_limits = true               # effort limits of the robot table
    full_torque_error = 0.01           # [rad] error at which P reaches the limit, in (0, 0.5]
    damping_ratio = 1.0                # [-], in [0, 10]

    [run]
    settle_time = 2.0                  # [s] simulated after the plan's end, in [0, 60]
    control_period = 0.005             # [s] controller tick (HRP-4: 200 Hz), in [0.001, 0.05];
    #                                  #   must equal the controller's tick and be a
    #                                  #   multiple of the simulator's step (1 ms)
    fall_height = 0.5                  # [m] pelvis height below which the robot fell, in
    #                                  #   (0, 1.5], below the pelvis in half-sitting (0.83 m)
    final_com_tolerance = 0.05         # [m] success: final COM to the plan's end, in (0, 0.5]
    max_time = 30.0                    # [s] optional cap on the simulated time, in (0, 3600]

The walk (plan + settle time, or max_time) lasts at most ``MAX_SIM_TIME`` = 3600 s of
simulated time; the loop keeps its log in memory, and ``run_scenario`` refuses a run
whose estimated memory exceeds what the machine has free.

The robot starts in half-sitting with its feet where the plan puts them
(FootstepPlan's initial stance, centred on the world origin).

Modules: ``cosim.scenario_schema`` (keys, ranges, checks), ``cosim.scenario_def``
(``Scenario`` and its builders), this one (reading and validating files, the run
timing); this one re-exports the names below.

Public API: ``Scenario`` (frozen dataclass), ``load_scenario(name_or_path)``,
``list_scenarios()``, ``scenario_path(name)``, ``SCENARIO_DIR``, ``MODES``,
``SOLE_KINDS``, ``TERRAIN_KINDS``, ``check_run_timing``. ``Scenario.digest()`` is a
hash of its contents (two runs of the same scenario have the same digest). The builders ``Scenario.build_plan()``,
``Scenario.build_terrain()``, ``Scenario.build_sole_model()`` and
``Scenario.build_noise()`` import walking_control / sole_fem / cosim physics
lazily, so loading a scenario stays cheap.
"""

from __future__ import annotations

import math
from pathlib import Path

from cosim.scenario_def import Scenario
from cosim.scenario_schema import (
    ANY_NUMBER,
    MAX_SIM_TIME,
    MAX_TERRAIN_AREA,
    MODES,
    NOISE_LIMITS,
    NOISE_PRESETS,
    NONNEG,
    PLAN_PRESETS,
    PLAN_STEP_KEYS,
    RUN_DEFAULTS,
    RUN_KEYS,
    SERVO_KEYS,
    SOLE_KINDS,
    TERRAIN_KEYS,
    TERRAIN_KINDS,
    TOP_KEYS,
    check_choice,
    check_table,
    check_terrain_area,
    check_value,
    within,
)
from sole_fem.errors import InputError
from sole_fem.toml_file import read_toml, shipped_names, shipped_toml

__all__ = [
    "Scenario",
    "load_scenario",
    "list_scenarios",
    "scenario_path",
    "scenario_from_dict",
    "check_run_timing",
    "SCENARIO_DIR",
    "MODES",
    "SOLE_KINDS",
    "TERRAIN_KINDS",
    "NOISE_PRESETS",
    "MAX_SIM_TIME",
    "MAX_TERRAIN_AREA",
]

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "data" / "scenarios"


# ------------------------------------------------------------------- loading
def scenario_path(name: str) -> Path:
    """Path of a shipped scenario by name, or of a file given by path."""
    return shipped_toml(name, SCENARIO_DIR, "scenario")


def list_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``data/scenarios/``."""
    return shipped_names(SCENARIO_DIR)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario by shipped name or by file path."""
    path = scenario_path(str(name_or_path))
    return scenario_from_dict(read_toml(path), path=path)


def check_run_timing(sc: Scenario, controller_dt: float, physics_step: float, plan_duration: float) -> int:
    """The checks of ``sc`` that need the controller and the simulator; returns the
    number of control ticks the walk will take.

    ``[run] control_period`` must equal the controller's tick ``controller_dt`` (its
    gains and pattern are built for it) and be a whole number of simulator steps
    ``physics_step``; the walk (``plan_duration`` + settle time, or ``max_time``)
    must be at most ``MAX_SIM_TIME``. Raises ``InputError`` naming the file and key.
    """
    where, dt = sc._where(), sc.control_period
    if abs(dt - controller_dt) > 1e-12:
        raise InputError(
            f"{where}: [run] control_period = {dt:g} s differs from the controller's tick "
            f"controller.dt = {controller_dt:g} s; allowed: {controller_dt:g} s (the "
            "controller's gains and walking pattern are built for its tick)"
        )
    n = round(dt / physics_step)
    if n < 1 or abs(n * physics_step - dt) > 1e-9:
        raise InputError(
            f"{where}: [run] control_period = {dt:g} s is not a multiple of the simulator's "
            f"step {physics_step:g} s; allowed: a whole number of steps"
        )
    t_stop = plan_duration + sc.settle_time
    if sc.max_time is not None:
        t_stop = min(t_stop, sc.max_time)
    if t_stop > MAX_SIM_TIME:
        raise InputError(
            f"{where}: the walk lasts {t_stop:g} s ([plan] {plan_duration:g} s + [run] "
            f"settle_time); allowed: at most {MAX_SIM_TIME:g} s of simulated time "
            "(fewer or shorter steps, or [run] max_time)"
        )
    return int(math.ceil(t_stop / dt - 1e-9))


def scenario_from_dict(data: dict, path: Path | None = None) -> Scenario:
    """Validate a parsed scenario table (see module docstring)."""
    where = str(path) if path else "scenario"
    if not isinstance(data, dict):
        raise ValueError(f"{where}: a scenario must be a TOML table")
    for key in data:
        if key not in TOP_KEYS:
            raise ValueError(f"{where}: top-level key {key!r} is unknown; allowed keys: {', '.join(sorted(TOP_KEYS))}")
    for key in ("name", "plan", "terrain"):
        if key not in data:
            raise ValueError(f"{where}: missing required key {key!r}")
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise ValueError(f"{where}: name must be a non-empty string")
    if path is not None and path.stem != name:
        raise ValueError(f"{where}: name = {name!r} must match the file name {path.stem!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ValueError(f"{where}: description must be a string")

    # plan
    plan_t = data["plan"]
    if not isinstance(plan_t, dict):
        raise ValueError(f"{where}: [plan] must be a table")
    if "preset" in plan_t:
        check_choice(where, "plan", "preset", plan_t["preset"], PLAN_PRESETS)
        others = sorted(set(plan_t) - {"preset"})
        if others:
            raise ValueError(
                f"{where}: [plan] preset = {plan_t['preset']!r} takes no other keys (got {', '.join(others)})"
            )
        plan = {"preset": plan_t["preset"]}
    else:
        plan = check_table(where, "plan", plan_t, PLAN_STEP_KEYS)
        if "n_steps" not in plan:
            raise ValueError(f'{where}: [plan] needs either preset = "paper" or n_steps (and step_length, ...)')

    # terrain
    terr_t = data["terrain"]
    if not isinstance(terr_t, dict):
        raise ValueError(f"{where}: [terrain] must be a table")
    kind = check_choice(where, "terrain", "kind", terr_t.get("kind"), TERRAIN_KINDS)
    terrain = check_table(where, "terrain", {k: v for k, v in terr_t.items() if k != "kind"}, TERRAIN_KEYS[kind])
    lo, hi = terrain.get("stone_min"), terrain.get("stone_max")
    if lo is not None and hi is not None and lo > hi:
        raise ValueError(f"{where}: [terrain] stone_min = {lo} must not exceed stone_max = {hi}")
    for a, b in (("x_min", "x_max"), ("y_min", "y_max")):
        if a in terrain and b in terrain and terrain[a] >= terrain[b]:
            raise ValueError(f"{where}: [terrain] {a} = {terrain[a]} must be below {b} = {terrain[b]}")
    check_terrain_area(where, kind, terrain)

    # sole
    sole_t = data.get("sole", {})
    if not isinstance(sole_t, dict):
        raise ValueError(f"{where}: [sole] must be a table")
    for key in sole_t:
        if key not in ("kind", "model"):
            raise ValueError(f"{where}: [sole] key {key!r} is unknown; allowed keys: kind, model")
    sole = check_choice(where, "sole", "kind", sole_t.get("kind", "bed"), SOLE_KINDS)
    sole_model = sole_t.get("model", "default")
    if not isinstance(sole_model, str) or not sole_model:
        raise ValueError(f'{where}: [sole] model must be "default" or a path to a SoleModel JSON file')

    # noise
    noise_t = data.get("noise", {})
    if not isinstance(noise_t, dict):
        raise ValueError(f"{where}: [noise] must be a table")
    preset = check_choice(where, "noise", "preset", noise_t.get("preset", "default"), NOISE_PRESETS)
    noise = {}
    for key, value in noise_t.items():
        if key == "preset":
            continue
        limit, unit = NOISE_LIMITS.get(key, (math.inf, ""))
        if isinstance(value, list):
            if len(value) != 3 or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value
            ):
                raise ValueError(
                    f"{where}: [noise] {key} = {value!r} is invalid; allowed: a number "
                    "(standard deviation >= 0) or 3 numbers (a bias vector)"
                )
            if any(abs(v) > limit for v in value):
                raise InputError(
                    f"{where}: [noise] {key} = {value!r} is invalid; allowed: 3 numbers "
                    f"of at most {limit:g} {unit} each"
                )
            noise[key] = tuple(float(v) for v in value)
        else:
            spec = ANY_NUMBER if key.endswith("_bias") else NONNEG
            if limit < math.inf:
                spec = within(-limit if key.endswith("_bias") else None, limit, unit, spec)
            noise[key] = check_value(where, "noise", key, value, spec)

    # servo
    servo_t = data.get("servo", {})
    if not isinstance(servo_t, dict):
        raise ValueError(f"{where}: [servo] must be a table")
    servo = {}
    for key, value in servo_t.items():
        if key not in SERVO_KEYS:
            raise ValueError(f"{where}: [servo] key {key!r} is unknown; allowed keys: {', '.join(sorted(SERVO_KEYS))}")
        if SERVO_KEYS[key] == "bool":
            if not isinstance(value, bool):
                raise ValueError(f"{where}: [servo] {key} = {value!r} is invalid; allowed: true or false")
            servo[key] = value
        else:
            servo[key] = check_value(where, "servo", key, value, SERVO_KEYS[key])

    # run
    run_t = data.get("run", {})
    if not isinstance(run_t, dict):
        raise ValueError(f"{where}: [run] must be a table")
    run = {**RUN_DEFAULTS, **check_table(where, "run", run_t, RUN_KEYS)}

    return Scenario(
        name=name,
        description=description,
        plan=plan,
        terrain_kind=kind,
        terrain=terrain,
        sole=sole,
        sole_model=sole_model,
        noise_preset=preset,
        noise=noise,
        servo=servo,
        settle_time=run["settle_time"],
        control_period=run["control_period"],
        fall_height=run["fall_height"],
        final_com_tolerance=run["final_com_tolerance"],
        max_time=run.get("max_time"),
        path=path,
    )
