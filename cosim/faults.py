"""Sensor faults injected into the co-simulation, to test the controller's fallback.

A ``Fault`` corrupts what the controller *reads* (``SensorReadings``), never the robot:

- ``ft_dropout``: the ``target`` foot's ("right"/"left") F/T reading is NaN from ``t``
  for ``duration`` s (a dropped bus frame, a dead sensor);
- ``imu_glitch``: the IMU orientation is turned by ``magnitude`` rad about the world x
  axis from ``t`` for ``duration`` s (an attitude-filter reset or a bit flip);
- ``encoder_stuck``: the encoder of joint ``target`` (a name of
  ``walking_control.robot_table.JOINT_NAMES``) repeats its value at ``t`` from then on
  for ``duration`` s (``inf``: to the end).

``parse_fault("KIND:T:DURATION[:TARGET[:MAGNITUDE]]")`` reads the command-line form
(``softsole walk --fault ...``); ``FaultInjector(faults).apply(readings)`` applies them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from sole_fem.gait import SIDES
from walking_control.sensors import SensorReadings

__all__ = ["Fault", "FaultInjector", "parse_fault", "KINDS"]

KINDS = ("ft_dropout", "imu_glitch", "encoder_stuck")


@dataclass(frozen=True)
class Fault:
    """One injected fault (see module docstring); times in s, magnitude in rad."""

    kind: str
    t: float
    duration: float
    target: str = ""
    magnitude: float = 0.0

    def __post_init__(self) -> None:
        from walking_control.robot_table import JOINT_NAMES

        if self.kind not in KINDS:
            raise ValueError(f"fault kind {self.kind!r} is unknown; allowed: {', '.join(KINDS)}")
        for name in ("t", "duration"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v) or v < 0:
                raise ValueError(f"fault {name} must be a time >= 0 in s, got {v!r}")
        if not math.isfinite(self.t):
            raise ValueError(f"fault t must be finite, got {self.t!r}")
        if self.kind == "ft_dropout" and self.target not in SIDES:
            raise ValueError(f"an ft_dropout needs target right or left, got {self.target!r}")
        if self.kind == "encoder_stuck" and self.target not in JOINT_NAMES:
            raise ValueError(
                f"an encoder_stuck needs a joint name as target, got {self.target!r}; allowed: {', '.join(JOINT_NAMES)}"
            )
        if self.kind == "imu_glitch" and not (math.isfinite(self.magnitude) and self.magnitude != 0):
            raise ValueError(f"an imu_glitch needs a non-zero finite magnitude in rad, got {self.magnitude!r}")

    def active(self, t: float) -> bool:
        return self.t - 1e-9 <= t < self.t + self.duration - 1e-9

    def to_dict(self) -> dict:
        d = asdict(self)
        if not math.isfinite(d["duration"]):
            d["duration"] = None
        return d


def parse_fault(text: str) -> Fault:
    """``KIND:T:DURATION[:TARGET[:MAGNITUDE]]`` → ``Fault`` (ValueError if malformed)."""
    parts = str(text).split(":")
    if len(parts) < 3 or len(parts) > 5:
        raise ValueError(
            f"--fault {text!r}: expected KIND:T:DURATION[:TARGET[:MAGNITUDE]], "
            f"e.g. ft_dropout:5.2:0.05:right or imu_glitch:6.0:0.02::0.1"
        )
    try:
        t, duration = float(parts[1]), float(parts[2])
        magnitude = float(parts[4]) if len(parts) > 4 and parts[4] else 0.0
    except ValueError:
        raise ValueError(f"--fault {text!r}: T, DURATION and MAGNITUDE must be numbers") from None
    return Fault(parts[0], t, duration, parts[3] if len(parts) > 3 else "", magnitude)


class FaultInjector:
    """Applies a list of ``Fault`` to each tick's readings."""

    def __init__(self, faults=()):
        faults = list(faults or ())
        for f in faults:
            if not isinstance(f, Fault):
                raise ValueError(f"faults must be cosim.faults.Fault objects, got {type(f).__name__}")
        self.faults = faults
        self._stuck: dict = {}
        if any(f.kind == "encoder_stuck" for f in faults):
            from walking_control.robot_table import JOINT_NAMES

            self._joint = {n: i for i, n in enumerate(JOINT_NAMES)}

    def apply(self, s: SensorReadings) -> SensorReadings:
        if not self.faults:
            return s
        t = float(s.t)
        changes: dict[str, Any] = {}
        for f in self.faults:
            if not f.active(t):
                continue
            if f.kind == "ft_dropout":
                changes[f"ft_{f.target}"] = np.full(6, np.nan)
            elif f.kind == "imu_glitch":
                c, sn = math.cos(f.magnitude), math.sin(f.magnitude)
                Rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -sn], [0.0, sn, c]])
                changes["imu_rotation"] = Rx @ np.asarray(changes.get("imu_rotation", s.imu_rotation), float)
            else:
                j = self._joint[f.target]
                q = np.array(changes.get("q", s.q), dtype=float)
                held = self._stuck.setdefault(id(f), float(q[j]))
                q[j] = held
                changes["q"] = q
        return replace(s, **changes) if changes else s
