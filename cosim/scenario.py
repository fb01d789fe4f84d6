"""Scenario files: what to walk, on what, with which sole, for how long.

A scenario is a TOML file in ``data/scenarios/`` (or anywhere, given by path).
It is validated when loaded; every mistake raises a ``ValueError`` that names the
file, the ``[section] key`` and what is allowed. Schema (units in brackets)::

    name = "paper_flat"                # must match the file stem
    description = "free text"

    [plan]                             # the footstep plan (walking_control.wpg)
    preset = "paper"                   # FootstepPlan.paper(): 4 steps over 0.20 m
    # ... or, instead of preset, the arguments of FootstepPlan.from_steps:
    # n_steps = 8                      # [-], >= 1
    # step_length = 0.05               # [m], forward length of one step
    # step_width = 0.17                # [m], lateral distance between the feet
    # turn = 0.0                       # [rad] yaw change per step
    # ssp = 1.0                        # [s] single-support duration, > 0
    # dsp = 2.0                        # [s] double-support duration, > 0
    # initial_dsp, final_dsp           # [s] first / last weight transfer (default dsp)
    # initial_hold, final_hold         # [s] standing before / after (default 1 s)
    # step_height = 0.04               # [m] swing apex; com_height = 0.78 [m]

    [terrain]
    kind = "flat" | "gravel" | "plank_to_gravel"
    seed = 0                           # [-] gravel packing seed, >= 0
    stone_min = 0.010                  # [m] smallest stone diameter (GravelGround d_min)
    stone_max = 0.020                  # [m] largest stone diameter (GravelGround d_max)
    packing = 0.6                      # [-] covered area fraction, relief = 0.004 [m]
    z = 0.0                            # [m] height of the highest stone tops / flat ground
    x_min = -0.35                      # [m] gravel patch x_min, x_max, y_min, y_max
    plank_length = 0.50                # [m] plank_to_gravel: plank over [x_min, x_min + length]
    plank_height = 0.0                 # [m] plank_to_gravel: top of the plank
    width = 0.6                        # [m] plank_to_gravel: width of plank and gravel
    # (see TERRAIN_KEYS for the keys of each kind)

    [sole]
    kind = "bed" | "rigid" | "ffrf" | "modal"  # default simulated sole (``--sole`` overrides)
    model = "default"                  # "default" = SoleModel.default(), or a JSON path

    [noise]
    preset = "default" | "none"        # sensor noise of the simulated sensors
    # further keys override fields of the simulator's noise dataclass

    [servo]                            # joint servos (cosim.exudyn_robot.ServoGains)
    velocity_feedforward = false       # feed the target velocity to the D term
    torque_limits = true               # effort limits of the robot table
    full_torque_error = 0.01           # [rad] error at which P reaches the limit
    damping_ratio = 1.0                # [-]

    [run]
    settle_time = 2.0                  # [s] simulated after the plan's end
    control_period = 0.005             # [s] controller tick (HRP-4: 200 Hz)
    fall_height = 0.5                  # [m] pelvis height below which the robot fell
    final_com_tolerance = 0.05         # [m] success: final COM to the plan's end
    max_time = 30.0                    # [s] optional cap on the simulated time

The robot starts in half-sitting with its feet where the plan puts them
(FootstepPlan's initial stance, centred on the world origin).

Public API: ``Scenario`` (frozen dataclass), ``load_scenario(name_or_path)``,
``list_scenarios()``, ``scenario_path(name)``, ``SCENARIO_DIR``, ``MODES``,
``SOLE_KINDS``, ``TERRAIN_KINDS``. The builders ``Scenario.build_plan()``,
``Scenario.build_terrain()``, ``Scenario.build_sole_model()`` and
``Scenario.build_noise()`` import walking_control / sole_fem / cosim physics
lazily, so loading a scenario stays cheap.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the tomli backport (a declared dependency)
    import tomli as tomllib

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

PLAN_STEP_KEYS = {
    "n_steps": (int, lambda v: v >= 1, "an integer >= 1"),
    "step_length": _ANY,
    "step_width": _POS,
    "turn": _ANY,
    "ssp": _POS,
    "dsp": _POS,
    "initial_dsp": _POS,
    "final_dsp": _POS,
    "step_height": _NONNEG,
    "com_height": _POS,
    "initial_hold": _NONNEG,
    "final_hold": _NONNEG,
}
PLAN_PRESETS = ("paper",)

_GRAVEL = {
    "seed": _SEED,
    "stone_min": _POS,
    "stone_max": _POS,
    "packing": _POS,
    "relief": _NONNEG,
    "z": _ANY,
    "x_min": _ANY,
    "x_max": _ANY,
}
TERRAIN_KEYS = {
    "flat": {"z": _ANY},
    "gravel": {**_GRAVEL, "y_min": _ANY, "y_max": _ANY},
    "plank_to_gravel": {**_GRAVEL, "plank_length": _POS, "plank_height": _ANY, "width": _POS},
}

#: [servo] keys: fields of cosim.exudyn_robot.ServoGains (number or bool).
SERVO_KEYS = {
    "full_torque_error": _POS,
    "damping_ratio": _NONNEG,
    "torque_limits": "bool",
    "velocity_feedforward": "bool",
}

RUN_KEYS = {
    "settle_time": _NONNEG,
    "control_period": _POS,
    "fall_height": _POS,
    "final_com_tolerance": _POS,
    "max_time": _POS,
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
        return SoleModel.from_json(path)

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
        if isinstance(value, list):
            if len(value) != 3 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                          and math.isfinite(v) for v in value):
                raise ValueError(f"{where}: [noise] {key} = {value!r} is invalid; allowed: a number "
                                 "(standard deviation >= 0) or 3 numbers (a bias vector)")
            noise[key] = tuple(float(v) for v in value)
        else:
            noise[key] = _check_value(where, "noise", key, value, _ANY if key.endswith("_bias") else _NONNEG)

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
