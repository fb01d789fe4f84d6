"""The factors a campaign varies, and how one set of values becomes one walk.

A factor value set (``params``: factor name -> value) turns into the arguments of
``cosim.loop.run_scenario`` — the sensor-noise ``seed``, the ``terrain_seed`` and a
``cosim.perturbation.Perturbation`` — by :func:`walk_arguments`, and into the
``softsole walk`` command that reproduces the run by :func:`walk_command` (``--seed``,
``--terrain-seed``, one ``--set NAME=VALUE`` per other factor; values printed with
``repr`` so that floats round-trip exactly).

Factors (see ``cosim.perturbation`` for the units and what each one does):
``terrain_seed``, ``noise_seed`` (integers >= 0), ``stone_max``, ``push_impulse``,
``push_direction``, ``push_phase``, ``sole_stiffness_scale``, ``tp_scale``,
``payload``, ``joint_stiffness_scale``, ``ft_bias``.

``terrain_seed`` and ``stone_max`` shape gravel: on a flat scenario they do not
apply, and :func:`walk_arguments` leaves them out (the same sample then walks the
flat ground once per noise seed).
"""

from __future__ import annotations

import math
import numbers
import shlex
from dataclasses import dataclass

from cosim import perturbation as pt

MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class Factor:
    """A campaign factor: ``integer`` values only; ``choices``: allowed words."""

    name: str
    unit: str
    integer: bool
    description: str
    choices: tuple = ()
    terrain_only: bool = False


FACTORS = {
    f.name: f
    for f in (
        Factor("terrain_seed", "", True, "gravel packing seed", terrain_only=True),
        Factor("noise_seed", "", True, "sensor-noise seed"),
        Factor("stone_max", "m", False, "largest stone diameter", terrain_only=True),
        Factor("push_impulse", "N·s", False, "push on the pelvis over 0.1 s"),
        Factor("push_direction", "deg", False, "push direction, 0 = forward, 90 = left"),
        Factor("push_phase", "", False, "push time: fraction of the gait cycle, or ssp / dsp", choices=pt.PUSH_PHASES),
        Factor("sole_stiffness_scale", "", False, "simulated sole's E / the controller model's"),
        Factor("tp_scale", "", False, "controller's T_p / its configured value"),
        Factor("payload", "kg", False, "mass added to the simulated torso"),
        Factor("joint_stiffness_scale", "", False, "simulated servos' stiffness / nominal"),
        Factor("ft_bias", "N", False, "vertical force bias of both F/T sensors"),
    )
}
NAMES = tuple(FACTORS)


def unknown_factor_error(name, where: str = "") -> ValueError:
    prefix = f"{where}: " if where else ""
    return ValueError(f"{prefix}factor {name!r} is unknown; allowed factors: {', '.join(NAMES)}")


def check_value(name: str, value, where: str = ""):
    """``value`` validated for factor ``name`` (int for integer factors, float or a
    choice word otherwise); a one-line ValueError naming both if not allowed."""
    prefix = f"{where}: " if where else ""
    if name not in FACTORS:
        raise unknown_factor_error(name, where)
    if FACTORS[name].integer:
        ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
        if not ok and isinstance(value, float) and value.is_integer():
            value, ok = int(value), True
        if not ok or not 0 <= int(value) <= MAX_SEED:
            raise ValueError(f"{prefix}{name} = {value!r} is invalid; allowed: an integer in [0, 2^63 - 1]")
        return int(value)
    try:
        return pt.check_value(name, value)
    except ValueError as exc:
        raise ValueError(f"{prefix}{exc}") from None


def applies(name: str, scenario) -> bool:
    """Whether factor ``name`` changes a walk of ``scenario`` (terrain factors need gravel)."""
    return not (FACTORS[name].terrain_only and scenario.terrain_kind == "flat")


def applies_row(name: str, row: dict) -> bool:
    """Whether factor ``name`` changed the run of a campaign row (its ``terrain``)."""
    return not (FACTORS[name].terrain_only and row.get("terrain") == "flat")


def walk_arguments(params: dict, scenario) -> dict:
    """``run_scenario`` keyword arguments ``seed``, ``terrain_seed``, ``perturbation``
    for the factor values ``params`` on ``scenario`` (factors that do not apply to
    it are left out)."""
    values = {k: check_value(k, v) for k, v in params.items() if applies(k, scenario)}
    seed = values.pop("noise_seed", 0)
    terrain_seed = values.pop("terrain_seed", None)
    return {"seed": seed, "terrain_seed": terrain_seed, "perturbation": pt.Perturbation.from_dict(values)}


def format_value(value) -> str:
    """A value as ``softsole walk --set`` reads it back exactly."""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse_value(name: str, text: str):
    """The value of factor ``name`` from command-line text (inverse of format_value)."""
    if name not in FACTORS:
        raise unknown_factor_error(name)
    f = FACTORS[name]
    if text in f.choices:
        return text
    try:
        value = int(text) if f.integer else float(text)
    except ValueError:
        allowed = "an integer" if f.integer else "a number" + (f" or {' or '.join(f.choices)}" if f.choices else "")
        raise ValueError(f"{name} = {text!r} is invalid; allowed: {allowed}") from None
    if not f.integer and not math.isfinite(value):
        raise ValueError(f"{name} = {text!r} is invalid; allowed: a finite number")
    return check_value(name, value)


def parse_set(text: str) -> tuple[str, object]:
    """``NAME=VALUE`` (``softsole walk --set``) -> (name, checked value)."""
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or not name or not value.strip():
        raise ValueError(f"--set {text!r} is invalid; allowed: NAME=VALUE with NAME one of {', '.join(NAMES)}")
    return name, parse_value(name, value.strip())


def walk_command(scenario_ref: str, mode: str, sole: str, params: dict, scenario, controller: str = "default") -> str:
    """The ``softsole walk`` command line that repeats the run (same seeds, same
    perturbation, same controller preset; nothing written but the usual run folder)."""
    args = walk_arguments(params, scenario)
    parts = [
        "softsole",
        "walk",
        "--scenario",
        scenario_ref,
        "--mode",
        mode,
        "--sole",
        sole,
        "--seed",
        str(args["seed"]),
    ]
    if controller != "default":
        parts += ["--controller", controller]
    if args["terrain_seed"] is not None:
        parts += ["--terrain-seed", str(args["terrain_seed"])]
    for name in NAMES:
        if name in params and name not in ("noise_seed", "terrain_seed") and applies(name, scenario):
            parts += ["--set", f"{name}={format_value(check_value(name, params[name]))}"]
    return shlex.join(parts)
