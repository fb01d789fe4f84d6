"""Input checks shared by the packages: each returns the checked value or raises a
``ValueError`` with a one-line message naming the input.

Standard library and numpy only, so that ``walking_control`` (which otherwise imports
only ``sole_fem.model``) and ``cosim`` can use them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["positive", "number", "time_step", "floats", "floats6", "vec2", "pose3"]


def _as_float(name: str, value: Any, what: str) -> float:
    """``value`` as a float, else ``ValueError`` "<name> must be <what>" (booleans are
    refused: ``True`` is not a number here)."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {value!r}") from None
    return v


def positive(name: str, value: object, unit: str | None = None) -> float:
    """``value`` as a positive finite float (booleans are refused); ``unit`` (e.g.
    ``"metres"``, ``"kg"``) is named in the message."""
    of = f" of {unit}" if unit else ""
    v = _as_float(name, value, f"a positive number{of}")
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number{of}, got {value!r}")
    return v


def number(name: str, v: object, positive: bool = False, nonneg: bool = False) -> float:
    """``v`` as a finite float (booleans are refused); optionally > 0 or >= 0."""
    x = _as_float(name, v, "a number")
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {v!r}")
    if positive and x <= 0:
        raise ValueError(f"{name} must be > 0, got {x!r}")
    if nonneg and x < 0:
        raise ValueError(f"{name} must be >= 0, got {x!r}")
    return x


def time_step(dt: object, name: str = "dt") -> float:
    """A time step in s: a positive finite float (booleans are refused)."""
    v = _as_float(name, dt, "a positive number (s)")
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive finite number (s), got {dt!r}")
    return v


def floats(name: str, v: Iterable[Any], n: int, what: str) -> tuple[float, ...]:
    """``v`` as a tuple of ``n`` finite floats; ``what`` says what they are."""
    try:
        vals = tuple(float(x) for x in v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {v!r}") from None
    if len(vals) != n:
        raise ValueError(f"{name} must be {what}, got {len(vals)} values")
    if not all(map(math.isfinite, vals)):
        raise ValueError(f"{name} must be finite, got {list(vals)}")
    return vals


def floats6(name: str, v: Iterable[Any]) -> list[float]:
    """``v`` as a list of 6 finite floats (a wrench or twist)."""
    try:
        if type(v) is np.ndarray and v.dtype == np.float64 and v.shape == (6,):
            vals: list[float] = v.tolist()  # fast path (same floats)
        else:
            vals = [float(x) for x in v]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 6-vector of numbers, got {v!r}") from None
    if len(vals) != 6:
        raise ValueError(f"{name} must be a 6-vector, got {len(vals)} values")
    if not all(map(math.isfinite, vals)):
        raise ValueError(f"{name} must be finite, got {vals}")
    return vals


def vec2(name: str, v: ArrayLike) -> np.ndarray:
    """``v`` as a finite (2,) array, a point (x, y) in m."""
    a = np.asarray(v, dtype=float)
    if a.shape != (2,):
        raise ValueError(f"{name} must be a 2-vector (x, y) in m, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


def pose3(name: str, v: Iterable[Any]) -> tuple[float, ...]:
    """``v`` as a planar pose (x, y, yaw) in m, m, rad: a tuple of 3 finite floats."""
    try:
        vals = list(v)
    except TypeError:
        raise ValueError(f"{name} must be (x, y, yaw) in m, m, rad, got {v!r}") from None
    if len(vals) != 3:
        raise ValueError(f"{name} must be (x, y, yaw) in m, m, rad, got {len(vals)} values")
    return tuple(number(f"{name}[{i}]", x) for i, x in enumerate(vals))
