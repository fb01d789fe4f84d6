"""The scenario schema (``cosim.scenario``'s module docstring): the keys of each
section, the physical range of each value, and the checks that apply them with a
one-line error naming the file, the ``[section] key`` and what is allowed.
"""

from __future__ import annotations

import math
from typing import Any

from sole_fem.errors import InputError

#: Controller modes (walking_control.controller.Controller ``mode``).
MODES = ("closed_loop", "open_loop", "rigid")
#: Simulated sole kinds (cosim.simulation.Simulation ``sole``).
SOLE_KINDS = ("bed", "rigid", "ffrf", "modal")
TERRAIN_KINDS = ("flat", "gravel", "plank_to_gravel")
NOISE_PRESETS = ("default", "none")

TOP_KEYS = {"name", "description", "plan", "terrain", "sole", "noise", "servo", "run"}

# (type, check, description of what is allowed)
POSITIVE = (float, lambda v: v > 0, "a number > 0")
NONNEG = (float, lambda v: v >= 0, "a number >= 0")
ANY_NUMBER = (float, lambda v: True, "a number")
SEED = (int, lambda v: v >= 0, "an integer >= 0")


def within(lo: float | None, hi: float, unit: str, base=POSITIVE):
    """``base`` (> 0, >= 0 or any number) further bounded to [lo, hi] (``unit``)."""
    typ, check, text = base
    lo_text = f"from {lo:g} to {hi:g}" if lo is not None else f"at most {hi:g}"
    return (
        typ,
        lambda v: check(v) and (lo is None or v >= lo) and v <= hi,
        f"{text}, {lo_text}{' ' + unit if unit else ''}",
    )


#: Simulated time of one walk at most (s): the loop keeps its log in memory.
MAX_SIM_TIME = 3600.0
#: Largest terrain patch (m²): the simulator samples it on a 0.5 mm grid
#: (cosim.terrain.DEFAULT_RESOLUTION; with its margins at most 8e6 samples).
MAX_TERRAIN_AREA = 1.5

PLAN_STEP_KEYS = {
    "n_steps": (int, lambda v: 1 <= v <= 1000, "an integer >= 1, at most 1000"),
    "step_length": ANY_NUMBER,  # the WPG bounds it by the leg reach; negative = backwards
    "step_width": POSITIVE,  # the WPG bounds it to [MIN_WIDTH, MAX_WIDTH]
    "turn": within(-0.785, 0.785, "rad (45 degrees per step)", ANY_NUMBER),
    "ssp": within(0.2, 10.0, "s"),
    "dsp": within(0.1, 10.0, "s"),
    "initial_dsp": within(0.1, 10.0, "s"),
    "final_dsp": within(0.1, 10.0, "s"),
    "step_height": NONNEG,  # the WPG bounds it by MAX_STEP_HEIGHT
    "com_height": within(0.3, 1.5, "m"),
    "initial_hold": within(None, 60.0, "s", NONNEG),
    "final_hold": within(None, 60.0, "s", NONNEG),
}
PLAN_PRESETS = ("paper",)

COORD = within(-5.0, 5.0, "m", ANY_NUMBER)
GRAVEL_KEYS = {
    "seed": SEED,
    "stone_min": within(0.001, 0.1, "m"),
    "stone_max": within(0.001, 0.1, "m"),
    "packing": within(0.05, 0.8, "(covered area fraction)"),
    "relief": within(None, 0.05, "m", NONNEG),
    "z": within(-1.0, 1.0, "m", ANY_NUMBER),
    "x_min": COORD,
    "x_max": COORD,
}
TERRAIN_KEYS = {
    "flat": {"z": within(-1.0, 1.0, "m", ANY_NUMBER)},
    "gravel": {**GRAVEL_KEYS, "y_min": COORD, "y_max": COORD},
    "plank_to_gravel": {
        **GRAVEL_KEYS,
        "plank_length": within(None, 10.0, "m"),
        "plank_height": within(-1.0, 1.0, "m", ANY_NUMBER),
        "width": within(None, 4.0, "m"),
    },
}

#: Upper bounds of the [noise] keys (fields of cosim.sensors_sim.SensorNoise): a
#: standard deviation (>= 0) or the size of a bias (either sign; each component).
NOISE_LIMITS = {
    "encoder_std": (0.1, "rad"),
    "encoder_velocity_std": (10.0, "rad/s"),
    "imu_orientation_std": (0.5, "rad"),
    "imu_gyro_std": (10.0, "rad/s"),
    "ft_force_std": (100.0, "N"),
    "ft_torque_std": (10.0, "N·m"),
    "encoder_bias": (0.1, "rad"),
    "imu_orientation_bias": (0.5, "rad"),
    "imu_gyro_bias": (1.0, "rad/s"),
    "ft_force_bias": (200.0, "N"),
    "ft_torque_bias": (20.0, "N·m"),
}

#: [servo] keys: fields of cosim.servos.ServoGains (number or bool).
SERVO_KEYS = {
    "full_torque_error": within(None, 0.5, "rad"),
    "damping_ratio": within(None, 10.0, "", NONNEG),
    "torque_limits": "bool",
    "velocity_feedforward": "bool",
}

RUN_KEYS = {
    "settle_time": within(None, 60.0, "s", NONNEG),
    "control_period": within(0.001, 0.05, "s"),
    "fall_height": within(None, 1.5, "m"),
    "final_com_tolerance": within(None, 0.5, "m"),
    "max_time": within(None, MAX_SIM_TIME, "s"),
}
RUN_DEFAULTS = {
    "settle_time": 2.0,
    "control_period": 0.005,
    "fall_height": 0.5,
    "final_com_tolerance": 0.05,
}


STONE_KEYS = {
    "stone_min": "d_min",
    "stone_max": "d_max",
    "packing": "packing",
    "relief": "relief",
    "z": "z",
    "seed": "seed",
}


def gravel_kwargs(p: dict) -> dict:
    """Map scenario gravel keys to ``sole_fem.ground.GravelGround`` arguments."""
    kw = {STONE_KEYS[k]: v for k, v in p.items() if k in STONE_KEYS}
    defaults = (-0.5, 0.5, -0.3, 0.3)  # GravelGround's default extent (m)
    kw["extent"] = tuple(p.get(k, d) for k, d in zip(("x_min", "x_max", "y_min", "y_max"), defaults))
    return kw


def plank_kwargs(p: dict) -> dict:
    """Map scenario plank-to-gravel keys to ``sole_fem.ground.PlankToGravel.make`` arguments."""
    kw = {STONE_KEYS[k]: v for k, v in p.items() if k in STONE_KEYS}
    x_start = p.get("x_min", -0.5)
    plank_length = p.get("plank_length", 0.5)
    x_max = p.get("x_max", x_start + plank_length + 1.0)
    if x_max <= x_start + plank_length:
        raise ValueError(
            f"x_max = {x_max} m leaves no gravel after the plank (x_min + plank_length = "
            f"{x_start + plank_length} m); allowed: x_max > x_min + plank_length"
        )
    kw.update(
        plank_length=plank_length,
        plank_top=p.get("plank_height", 0.0),
        x_start=x_start,
        gravel_length=x_max - x_start - plank_length,
        width=p.get("width", 0.6),
    )
    return kw


def check_value(where: str, section: str, key: str, value: Any, spec) -> Any:
    typ, check, allowed = spec
    original = value
    if typ is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if ok:
            value = float(value)
            ok = math.isfinite(value)
    else:
        ok = isinstance(value, int) and not isinstance(value, bool)
    if not ok or not check(value):
        raise ValueError(f"{where}: [{section}] {key} = {original!r} is invalid; allowed: {allowed}")
    return value


def check_table(where: str, section: str, table: Any, specs: dict, extra_ok=()) -> dict:
    if not isinstance(table, dict):
        raise ValueError(f"{where}: [{section}] must be a table")
    out = {}
    for key, value in table.items():
        if key in extra_ok:
            continue
        if key not in specs:
            allowed = sorted(set(specs) | set(extra_ok))
            raise ValueError(f"{where}: [{section}] key {key!r} is unknown; allowed keys: {', '.join(allowed)}")
        out[key] = check_value(where, section, key, value, specs[key])
    return out


def check_choice(where: str, section: str, key: str, value: Any, choices) -> str:
    if value not in choices:
        raise ValueError(f"{where}: [{section}] {key} = {value!r} is invalid; allowed: {', '.join(choices)}")
    return value


def check_terrain_area(where: str, kind: str, terrain: dict) -> None:
    if kind == "flat":
        return
    if kind == "gravel":
        x0, x1, y0, y1 = gravel_kwargs(terrain)["extent"]
        what = "(x_max - x_min) * (y_max - y_min)"
    else:
        x0 = terrain.get("x_min", -0.5)
        x1 = terrain.get("x_max", x0 + terrain.get("plank_length", 0.5) + 1.0)
        y0, y1 = 0.0, terrain.get("width", 0.6)
        what = "(x_max - x_min) * width"
    area = (x1 - x0) * (y1 - y0)
    if area > MAX_TERRAIN_AREA:
        raise InputError(
            f"{where}: [terrain] covers {what} = {area:.3g} m²; allowed: at most "
            f"{MAX_TERRAIN_AREA:g} m² (the simulator samples it on a 0.5 mm grid)"
        )
    from cosim.terrain import DEFAULT_RESOLUTION, MAX_GRID_SAMPLES, grid_shape

    nx, ny = grid_shape((x0, x1, y0, y1))
    if nx * ny > MAX_GRID_SAMPLES:  # a long thin strip: the grid's margins count too
        raise InputError(
            f"{where}: [terrain] {x1 - x0:.3g} m x {y1 - y0:.3g} m needs {nx * ny} height samples on the "
            f"{1e3 * DEFAULT_RESOLUTION:g} mm grid with its margins; allowed: at most {MAX_GRID_SAMPLES:.0e}"
        )
