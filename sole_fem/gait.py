"""The gait vocabulary every package shares: foot sides and support phases.

``Side`` ("right" / "left") and ``Phase`` ("dsp": double support, "ssp": single
support) are ``Literal`` types; ``check_side`` / ``check_phase`` check a value given at
a boundary (a scenario, a CLI option, an API argument) and raise a one-line
``ValueError`` naming it otherwise. Standard library only.
"""

from __future__ import annotations

from typing import Literal

__all__ = ["Side", "Phase", "SIDES", "PHASES", "check_side", "check_phase", "other_side"]

Side = Literal["right", "left"]
Phase = Literal["dsp", "ssp"]
SIDES: tuple[Side, ...] = ("right", "left")
PHASES: tuple[Phase, ...] = ("ssp", "dsp")


def check_side(name: str, value: object) -> Side:
    """``value`` if it is a side, else ``ValueError`` naming ``name``."""
    if value not in SIDES:
        raise ValueError(f"{name} must be one of {SIDES}, got {value!r}")
    return value


def check_phase(name: str, value: object) -> Phase:
    """``value`` if it is a support phase, else ``ValueError`` naming ``name``."""
    if value not in PHASES:
        raise ValueError(f"{name} must be one of {PHASES}, got {value!r}")
    return value


def other_side(side: Side) -> Side:
    """The other foot."""
    return "left" if side == "right" else "right"
