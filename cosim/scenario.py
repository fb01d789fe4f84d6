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
    # MAX_TERRAIN_AREA = 4 m² (the simulator samples it on a 1 mm grid)

    [sole]
    kind = "bed" | "rigid" | "ffrf" | "modal"  # default simulated sole (``--sole`` overrides)
    model = "default"                  # "default" = SoleModel.default(), or a JSON path

    [noise]
    preset = "default" | "none"        # sensor noise of the simulated sensors
    # further keys override fields of the simulator's noise dataclass
    # (cosim.sensors_sim.SensorNoise): standard deviations >= 0, biases a number or
    # 3 numbers; NOISE_LIMITS bounds each (e.g. ft_force_std <= 100 N)

    [servo]                            # joint servos (cosim.exudyn_robot.ServoGains)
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
import numbers
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the tomli backport (a declared dependency)
    import tomli as tomllib

from sole_fem.errors import InputError

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "data" / "scenarios"

#: Controller modes (walking_control.controller.Controller ``mode``).
MODES = ("closed_loop", "open_loop", "rigid")
#: Simulated sole kinds (cosim.simulation.Simulation ``sole``).
SOLE_KINDS = ("bed", "rigid", "ffrf", "modal")
TERRAIN_KINDS = ("flat", "gravel", "plank_to_gravel")
NOISE_PRESETS = ("default", "none")

_TOP_KEYS = {"name", "description", "plan", "terrain", "sole", "noise", "servo", "run"}

# (type, check, description of what is allowed)
_POS = (float, lambda v: v > 0, "a number > 0")
_NONNEG = (float, lambda v: v >= 0, "a number >= 0")
_ANY = (float, lambda v: True, "a number")
_SEED = (int, lambda v: v >= 0, "an integer >= 0")


def _within(lo: float | None, hi: float, unit: str, base=_POS):
    """``base`` (> 0, >= 0 or any number) further bounded to [lo, hi] (``unit``)."""
    typ, check, text = base
    lo_text = f"from {lo:g} to {hi:g}" if lo is not None else f"at most {hi:g}"
    return (typ, lambda v: check(v) and (lo is None or v >= lo) and v <= hi,
            f"{text}, {lo_text}{' ' + unit if unit else ''}")


#: Simulated time of one walk at most (s): the loop keeps its log in memory.
MAX_SIM_TIME = 3600.0
#: Largest terrain patch (m²): the simulator samples it on a 1 mm grid.
MAX_TERRAIN_AREA = 4.0

PLAN_STEP_KEYS = {
    "n_steps": (int, lambda v: 1 <= v <= 1000, "an integer >= 1, at most 1000"),
    "step_length": _ANY,  # the WPG bounds it by the leg reach; negative = backwards
    "step_width": _POS,  # the WPG bounds it to [MIN_WIDTH, MAX_WIDTH]
    "turn": _within(-0.785, 0.785, "rad (45 degrees per step)", _ANY),
    "ssp": _within(0.2, 10.0, "s"),
    "dsp": _within(0.1, 10.0, "s"),
    "initial_dsp": _within(0.1, 10.0, "s"),
    "final_dsp": _within(0.1, 10.0, "s"),
    "step_height": _NONNEG,  # the WPG bounds it by MAX_STEP_HEIGHT
    "com_height": _within(0.3, 1.5, "m"),
    "initial_hold": _within(None, 60.0, "s", _NONNEG),
    "final_hold": _within(None, 60.0, "s", _NONNEG),
}
PLAN_PRESETS = ("paper",)

_COORD = _within(-5.0, 5.0, "m", _ANY)
_GRAVEL = {
    "seed": _SEED,
    "stone_min": _within(0.001, 0.1, "m"),
    "stone_max": _within(0.001, 0.1, "m"),
    "packing": _within(0.05, 0.8, "(covered area fraction)"),
    "relief": _within(None, 0.05, "m", _NONNEG),
    "z": _within(-1.0, 1.0, "m", _ANY),
    "x_min": _COORD,
    "x_max": _COORD,
}
TERRAIN_KEYS = {
    "flat": {"z": _within(-1.0, 1.0, "m", _ANY)},
    "gravel": {**_GRAVEL, "y_min": _COORD, "y_max": _COORD},
    "plank_to_gravel": {**_GRAVEL, "plank_length": _within(None, 10.0, "m"),
                        "plank_height": _within(-1.0, 1.0, "m", _ANY), "width": _within(None, 4.0, "m")},
}

#: Upper bounds of the [noise] keys (fields of cosim.sensors_sim.SensorNoise): a
#: standard deviation (>= 0) or the size of a bias (either sign; each component).
NOISE_LIMITS = {
    "encoder_std": (0.1, "rad"), "encoder_velocity_std": (10.0, "rad/s"),
    "imu_orientation_std": (0.5, "rad"), "imu_gyro_std": (10.0, "rad/s"),
    "ft_force_std": (100.0, "N"), "ft_torque_std": (10.0, "N·m"),
    "encoder_bias": (0.1, "rad"), "imu_orientation_bias": (0.5, "rad"),
    "imu_gyro_bias": (1.0, "rad/s"), "ft_force_bias": (200.0, "N"), "ft_torque_bias": (20.0, "N·m"),
}

#: [servo] keys: fields of cosim.exudyn_robot.ServoGains (number or bool).
SERVO_KEYS = {
    "full_torque_error": _within(None, 0.5, "rad"),
    "damping_ratio": _within(None, 10.0, "", _NONNEG),
    "torque_limits": "bool",
    "velocity_feedforward": "bool",
}

RUN_KEYS = {
    "settle_time": _within(None, 60.0, "s", _NONNEG),
    "control_period": _within(0.001, 0.05, "s"),
    "fall_height": _within(None, 1.5, "m"),
    "final_com_tolerance": _within(None, 0.5, "m"),
    "max_time": _within(None, MAX_SIM_TIME, "s"),
}
RUN_DEFAULTS = {
    "settle_time": 2.0,
    "control_period": 0.005,
    "fall_height": 0.5,
    "final_com_tolerance": 0.05,
}


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see the module docstring for every field and unit)."""

    name: str
    description: str
    plan: dict
    terrain_kind: str
    terrain: dict
    sole: str
    sole_model: str
    noise_preset: str
    noise: dict
    servo: dict
    settle_time: float
    control_period: float
    fall_height: float
    final_com_tolerance: float
    max_time: float | None = None
    path: Path | None = field(default=None, compare=False)

    # ----------------------------------------------------------------- builders
    def _where(self) -> str:
        return str(self.path) if self.path else f"scenario {self.name!r}"

    def build_plan(self):
        """The ``walking_control.wpg.FootstepPlan`` of this scenario."""
        from walking_control.wpg import FootstepPlan

        try:
            if "preset" in self.plan:
                return FootstepPlan.paper()
            return FootstepPlan.from_steps(**self.plan)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{self._where()}: [plan] {exc}") from exc

    def build_terrain(self):
        """The terrain object of ``sole_fem.ground`` (FlatGround / GravelGround / PlankToGravel)."""
        from sole_fem import ground

        p = dict(self.terrain)
        try:
            if self.terrain_kind == "flat":
                return ground.FlatGround(**p)
            if self.terrain_kind == "gravel":
                return ground.GravelGround(**_gravel_kwargs(p))
            return ground.PlankToGravel.make(**_plank_kwargs(p))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{self._where()}: [terrain] {exc}") from exc

    def build_sole_model(self):
        """The ``sole_fem.model.SoleModel`` the controller (and the bed sole) use."""
        from sole_fem.model import SoleModel

        if self.sole_model == "default":
            return SoleModel.default()
        path = Path(self.sole_model)
        if not path.is_absolute() and self.path is not None:
            path = self.path.parent / path
        if not path.exists():
            raise ValueError(f"{self._where()}: [sole] model file {str(path)!r} does not exist")
        if not path.is_file():
            raise InputError(f"{self._where()}: [sole] model = {self.sole_model!r} is a folder; allowed: "
                             "\"default\" or a SoleModel JSON file (softsole stiffness --out FILE)")
        try:
            return SoleModel.from_json(path)
        except ValueError as exc:
            raise InputError(f"{self._where()}: [sole] model: {exc}") from exc

    def build_noise(self):
        """The simulator's sensor noise (``cosim.sensors_sim.SensorNoise``) of this scenario."""
        from cosim.sensors_sim import make_noise

        try:
            return make_noise(self.noise_preset, **self.noise)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{self._where()}: [noise] {exc}") from exc

    def build_servo_gains(self):
        """``cosim.exudyn_robot.ServoGains`` from the [servo] table (None: simulator defaults)."""
        if not self.servo:
            return None
        from cosim.exudyn_robot import ServoGains

        try:
            return ServoGains(**self.servo)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{self._where()}: [servo] {exc}") from exc

    @property
    def terrain_seed(self) -> int | None:
        """The gravel's packing seed (None on flat ground)."""
        return None if self.terrain_kind == "flat" else int(self.terrain.get("seed", 0))

    def with_terrain_seed(self, seed: int) -> "Scenario":
        """A copy whose ``[terrain] seed`` is ``seed``: other stones, nothing else."""
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
            raise ValueError(f"terrain seed {seed!r} is invalid; allowed: an integer >= 0")
        if self.terrain_kind == "flat":
            raise ValueError(f"a terrain seed needs a gravel terrain; {self._where()} is flat")
        return replace(self, terrain={**self.terrain, "seed": int(seed)})

    def digest(self) -> str:
        """SHA-256 of the scenario's contents (not its path): equal for two runs of the
        same scenario, whatever file it was read from."""
        import hashlib
        import json

        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "path"}
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=repr).encode()).hexdigest()

    def with_overrides(self, **changes) -> "Scenario":
        """A copy with some fields replaced (e.g. ``sole="rigid"``), validated."""
        if "sole" in changes and changes["sole"] not in SOLE_KINDS:
            raise ValueError(f"sole {changes['sole']!r} is unknown; allowed: {', '.join(SOLE_KINDS)}")
        return replace(self, **changes)


_STONE_KEYS = {"stone_min": "d_min", "stone_max": "d_max", "packing": "packing",
               "relief": "relief", "z": "z", "seed": "seed"}


def _gravel_kwargs(p: dict) -> dict:
    """Map scenario gravel keys to ``sole_fem.ground.GravelGround`` arguments."""
    kw = {_STONE_KEYS[k]: v for k, v in p.items() if k in _STONE_KEYS}
    defaults = (-0.5, 0.5, -0.3, 0.3)  # GravelGround's default extent (m)
    kw["extent"] = tuple(p.get(k, d) for k, d in zip(("x_min", "x_max", "y_min", "y_max"), defaults))
    return kw


def _plank_kwargs(p: dict) -> dict:
    """Map scenario plank-to-gravel keys to ``sole_fem.ground.PlankToGravel.make`` arguments."""
    kw = {_STONE_KEYS[k]: v for k, v in p.items() if k in _STONE_KEYS}
    x_start = p.get("x_min", -0.5)
    plank_length = p.get("plank_length", 0.5)
    x_max = p.get("x_max", x_start + plank_length + 1.0)
    if x_max <= x_start + plank_length:
        raise ValueError(
            f"x_max = {x_max} m leaves no gravel after the plank (x_min + plank_length = "
            f"{x_start + plank_length} m); allowed: x_max > x_min + plank_length"
        )
    kw.update(plank_length=plank_length, plank_top=p.get("plank_height", 0.0), x_start=x_start,
              gravel_length=x_max - x_start - plank_length, width=p.get("width", 0.6))
    return kw


# ------------------------------------------------------------------- loading
def scenario_path(name: str) -> Path:
    """Path of a shipped scenario by name, or of a file given by path."""
    p = Path(name)
    if p.suffix == ".toml" or p.exists() or "/" in name:
        if not p.exists():
            raise ValueError(f"scenario file {name!r} does not exist")
        if not p.is_file():
            raise InputError(f"scenario {name!r} is a folder; allowed: a shipped scenario name or a .toml file")
        return p
    p = SCENARIO_DIR / f"{name}.toml"
    if not p.exists():
        raise ValueError(
            f"scenario {name!r} is unknown; shipped scenarios: {', '.join(list_scenarios()) or '(none)'}"
            " (or give a path to a .toml file)"
        )
    return p


def list_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``data/scenarios/``."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario by shipped name or by file path."""
    path = scenario_path(str(name_or_path))
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot be read as a TOML text file "
                         f"({getattr(exc, 'strerror', None) or exc})") from None
    return scenario_from_dict(data, path=path)


def _check_value(where: str, section: str, key: str, value: Any, spec) -> Any:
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


def _check_table(where: str, section: str, table: Any, specs: dict, extra_ok=()) -> dict:
    if not isinstance(table, dict):
        raise ValueError(f"{where}: [{section}] must be a table")
    out = {}
    for key, value in table.items():
        if key in extra_ok:
            continue
        if key not in specs:
            allowed = sorted(set(specs) | set(extra_ok))
            raise ValueError(
                f"{where}: [{section}] key {key!r} is unknown; allowed keys: {', '.join(allowed)}"
            )
        out[key] = _check_value(where, section, key, value, specs[key])
    return out


def _check_choice(where: str, section: str, key: str, value: Any, choices) -> str:
    if value not in choices:
        raise ValueError(
            f"{where}: [{section}] {key} = {value!r} is invalid; allowed: {', '.join(choices)}"
        )
    return value


def _check_terrain_area(where: str, kind: str, terrain: dict) -> None:
    if kind == "flat":
        return
    if kind == "gravel":
        x0, x1, y0, y1 = _gravel_kwargs(terrain)["extent"]
        what = "(x_max - x_min) * (y_max - y_min)"
    else:
        x0 = terrain.get("x_min", -0.5)
        x1 = terrain.get("x_max", x0 + terrain.get("plank_length", 0.5) + 1.0)
        y0, y1 = 0.0, terrain.get("width", 0.6)
        what = "(x_max - x_min) * width"
    area = (x1 - x0) * (y1 - y0)
    if area > MAX_TERRAIN_AREA:
        raise InputError(f"{where}: [terrain] covers {what} = {area:.3g} m²; allowed: at most "
                         f"{MAX_TERRAIN_AREA:g} m² (the simulator samples it on a 1 mm grid)")


def check_run_timing(sc: "Scenario", controller_dt: float, physics_step: float, plan_duration: float) -> int:
    """The checks of ``sc`` that need the controller and the simulator; returns the
    number of control ticks the walk will take.

    ``[run] control_period`` must equal the controller's tick ``controller_dt`` (its
    gains and pattern are built for it) and be a whole number of simulator steps
    ``physics_step``; the walk (``plan_duration`` + settle time, or ``max_time``)
    must be at most ``MAX_SIM_TIME``. Raises ``InputError`` naming the file and key.
    """
    where, dt = sc._where(), sc.control_period
    if abs(dt - controller_dt) > 1e-12:
        raise InputError(f"{where}: [run] control_period = {dt:g} s differs from the controller's tick "
                         f"controller.dt = {controller_dt:g} s; allowed: {controller_dt:g} s (the "
                         "controller's gains and walking pattern are built for its tick)")
    n = round(dt / physics_step)
    if n < 1 or abs(n * physics_step - dt) > 1e-9:
        raise InputError(f"{where}: [run] control_period = {dt:g} s is not a multiple of the simulator's "
                         f"step {physics_step:g} s; allowed: a whole number of steps")
    t_stop = plan_duration + sc.settle_time
    if sc.max_time is not None:
        t_stop = min(t_stop, sc.max_time)
    if t_stop > MAX_SIM_TIME:
        raise InputError(f"{where}: the walk lasts {t_stop:g} s ([plan] {plan_duration:g} s + [run] "
                         f"settle_time); allowed: at most {MAX_SIM_TIME:g} s of simulated time "
                         "(fewer or shorter steps, or [run] max_time)")
    return int(math.ceil(t_stop / dt - 1e-9))


def scenario_from_dict(data: dict, path: Path | None = None) -> Scenario:
    """Validate a parsed scenario table (see module docstring)."""
    where = str(path) if path else "scenario"
    if not isinstance(data, dict):
        raise ValueError(f"{where}: a scenario must be a TOML table")
    for key in data:
        if key not in _TOP_KEYS:
            raise ValueError(
                f"{where}: top-level key {key!r} is unknown; allowed keys: {', '.join(sorted(_TOP_KEYS))}"
            )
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
        _check_choice(where, "plan", "preset", plan_t["preset"], PLAN_PRESETS)
        others = sorted(set(plan_t) - {"preset"})
        if others:
            raise ValueError(
                f"{where}: [plan] preset = {plan_t['preset']!r} takes no other keys (got {', '.join(others)})"
            )
        plan = {"preset": plan_t["preset"]}
    else:
        plan = _check_table(where, "plan", plan_t, PLAN_STEP_KEYS)
        if "n_steps" not in plan:
            raise ValueError(f"{where}: [plan] needs either preset = \"paper\" or n_steps (and step_length, ...)")

    # terrain
    terr_t = data["terrain"]
    if not isinstance(terr_t, dict):
        raise ValueError(f"{where}: [terrain] must be a table")
    kind = _check_choice(where, "terrain", "kind", terr_t.get("kind"), TERRAIN_KINDS)
    terrain = _check_table(where, "terrain", {k: v for k, v in terr_t.items() if k != "kind"},
                           TERRAIN_KEYS[kind])
    lo, hi = terrain.get("stone_min"), terrain.get("stone_max")
    if lo is not None and hi is not None and lo > hi:
        raise ValueError(f"{where}: [terrain] stone_min = {lo} must not exceed stone_max = {hi}")
    for a, b in (("x_min", "x_max"), ("y_min", "y_max")):
        if a in terrain and b in terrain and terrain[a] >= terrain[b]:
            raise ValueError(f"{where}: [terrain] {a} = {terrain[a]} must be below {b} = {terrain[b]}")
    _check_terrain_area(where, kind, terrain)

    # sole
    sole_t = data.get("sole", {})
    if not isinstance(sole_t, dict):
        raise ValueError(f"{where}: [sole] must be a table")
    for key in sole_t:
        if key not in ("kind", "model"):
            raise ValueError(f"{where}: [sole] key {key!r} is unknown; allowed keys: kind, model")
    sole = _check_choice(where, "sole", "kind", sole_t.get("kind", "bed"), SOLE_KINDS)
    sole_model = sole_t.get("model", "default")
    if not isinstance(sole_model, str) or not sole_model:
        raise ValueError(f"{where}: [sole] model must be \"default\" or a path to a SoleModel JSON file")

    # noise
    noise_t = data.get("noise", {})
    if not isinstance(noise_t, dict):
        raise ValueError(f"{where}: [noise] must be a table")
    preset = _check_choice(where, "noise", "preset", noise_t.get("preset", "default"), NOISE_PRESETS)
    noise = {}
    for key, value in noise_t.items():
        if key == "preset":
            continue
        limit, unit = NOISE_LIMITS.get(key, (math.inf, ""))
        if isinstance(value, list):
            if len(value) != 3 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                          and math.isfinite(v) for v in value):
                raise ValueError(f"{where}: [noise] {key} = {value!r} is invalid; allowed: a number "
                                 "(standard deviation >= 0) or 3 numbers (a bias vector)")
            if any(abs(v) > limit for v in value):
                raise InputError(f"{where}: [noise] {key} = {value!r} is invalid; allowed: 3 numbers "
                                 f"of at most {limit:g} {unit} each")
            noise[key] = tuple(float(v) for v in value)
        else:
            spec = _ANY if key.endswith("_bias") else _NONNEG
            if limit < math.inf:
                spec = _within(-limit if key.endswith("_bias") else None, limit, unit, spec)
            noise[key] = _check_value(where, "noise", key, value, spec)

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
            servo[key] = _check_value(where, "servo", key, value, SERVO_KEYS[key])

    # run
    run_t = data.get("run", {})
    if not isinstance(run_t, dict):
        raise ValueError(f"{where}: [run] must be a table")
    run = {**RUN_DEFAULTS, **_check_table(where, "run", run_t, RUN_KEYS)}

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
