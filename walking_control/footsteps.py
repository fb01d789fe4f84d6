"""Footstep plans: where each foot lands and when (``docs/controller.md`` §5).

World frame W: x forward, y left, z up, ground at z = 0. A foot pose is that of its
sole frame (centre of the sole, the ``r_sole`` / ``l_sole`` frame), given as
(x, y, yaw) on the ground (m, m, rad); feet stay horizontal.

``Footstep(side, x, y, yaw=0.0)``; ``FootstepPlan(steps, initial_right, initial_left,
ssp, dsp, initial_dsp, final_dsp, com_height, step_height, initial_hold, final_hold)``,
validated on construction (sides alternate; every footstep within the leg reach of
``walking_control.reach``): ``from_steps(...)``, ``paper()``, ``from_dict`` /
``to_dict``, ``load(path)`` / ``save(path)`` (.toml or .json, atomic), ``duration``,
``final_feet()``, ``final_com()``. The timeline a plan gives is described in
``walking_control.wpg``.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sole_fem.atomic import write_text
from sole_fem.checks import number, pose3
from sole_fem.gait import SIDES, Side, check_side, other_side
from walking_control.reach import check_reach

__all__ = ["SIDES", "MAX_STEP_HEIGHT", "HIP_SPACING", "Footstep", "FootstepPlan"]

MAX_STEP_HEIGHT = 0.2  # m
HIP_SPACING = 0.17  # m, the robot's foot-to-foot distance in half-sitting


@dataclass(frozen=True)
class Footstep:
    """Where a foot lands: side "right"/"left", sole centre (x, y) in m, yaw in rad."""

    side: Side
    x: float
    y: float
    yaw: float = 0.0

    @property
    def pose(self) -> tuple:
        return (self.x, self.y, self.yaw)


_PLAN_KEYS = (
    "steps",
    "initial_right",
    "initial_left",
    "ssp",
    "dsp",
    "initial_dsp",
    "final_dsp",
    "com_height",
    "step_height",
    "initial_hold",
    "final_hold",
)


@dataclass
class FootstepPlan:
    """A footstep plan (validated on construction; see module docstring for limits).

    steps: footsteps in order (sides alternate); initial_right / initial_left: the
    starting sole poses (x, y, yaw) (m, m, rad); ssp, dsp: single/double support
    durations (s); initial_dsp: first weight transfer (s); final_dsp: last transfer
    to both feet (s); com_height: z_c (m); step_height: swing apex height (m);
    initial_hold / final_hold: standing time before the first transfer and after the
    last one (s), both feet loaded, ZMP at the middle of the feet.
    """

    steps: list
    initial_right: tuple = (0.0, -HIP_SPACING / 2, 0.0)
    initial_left: tuple = (0.0, HIP_SPACING / 2, 0.0)
    ssp: float = 1.0
    dsp: float = 2.0
    initial_dsp: float = 2.0
    final_dsp: float = 2.0
    com_height: float = 0.78
    step_height: float = 0.04
    initial_hold: float = 1.0
    final_hold: float = 1.0

    def __post_init__(self) -> None:
        self.initial_right = pose3("initial_right", self.initial_right)
        self.initial_left = pose3("initial_left", self.initial_left)
        for name in ("ssp", "dsp", "initial_dsp", "final_dsp", "com_height"):
            setattr(self, name, number(name, getattr(self, name), positive=True))
        self.step_height = number("step_height", self.step_height, nonneg=True)
        self.initial_hold = number("initial_hold", self.initial_hold, nonneg=True)
        self.final_hold = number("final_hold", self.final_hold, nonneg=True)
        if self.step_height > MAX_STEP_HEIGHT:
            raise ValueError(f"step_height {self.step_height} m is above the allowed {MAX_STEP_HEIGHT} m")
        steps = []
        for i, s in enumerate(list(self.steps) if self.steps is not None else []):
            if isinstance(s, dict):
                unknown = set(s) - {"side", "x", "y", "yaw"}
                if unknown:
                    raise ValueError(f"footstep {i + 1}: unknown keys {sorted(unknown)}; allowed: side, x, y, yaw")
                try:
                    s = Footstep(s["side"], s["x"], s["y"], s.get("yaw", 0.0))
                except KeyError as exc:
                    raise ValueError(f"footstep {i + 1} needs side, x and y (missing {exc})") from None
            if not isinstance(s, Footstep):
                raise ValueError(f"footstep {i + 1} must be a Footstep or a dict, got {type(s).__name__}")
            check_side(f"footstep {i + 1}: side", s.side)
            steps.append(
                Footstep(
                    s.side,
                    number(f"footstep {i + 1} x", s.x),
                    number(f"footstep {i + 1} y", s.y),
                    number(f"footstep {i + 1} yaw", s.yaw),
                )
            )
        if not steps:
            raise ValueError("a footstep plan needs at least one footstep")
        for i in range(1, len(steps)):
            if steps[i].side == steps[i - 1].side:
                raise ValueError(f"footsteps must alternate sides: footsteps {i} and {i + 1} are both {steps[i].side}")
        self.steps = steps
        # reach: initial stance, then each footstep against the foot that stands
        check_reach("the initial stance", "left", self.initial_left, self.initial_left, self.initial_right)
        feet = {"right": self.initial_right, "left": self.initial_left}
        for i, s in enumerate(steps):
            check_reach(f"footstep {i + 1} ({s.side})", s.side, s.pose, feet[s.side], feet[other_side(s.side)])
            feet[s.side] = s.pose

    # ------------------------------------------------------------ derived
    @property
    def duration(self) -> float:
        """Total time of the plan (s)."""
        n = len(self.steps)
        return (
            self.initial_hold + self.initial_dsp + n * self.ssp + (n - 1) * self.dsp + self.final_dsp + self.final_hold
        )

    def final_feet(self) -> tuple:
        """(pose_R, pose_L) at the end of the plan, each (x, y, yaw)."""
        feet = {"right": self.initial_right, "left": self.initial_left}
        for s in self.steps:
            feet[s.side] = s.pose
        return feet["right"], feet["left"]

    def final_com(self) -> np.ndarray:
        """(x, y) of the middle of the final feet (m): where the COM comes to rest."""
        r, l = self.final_feet()
        return np.array([(r[0] + l[0]) / 2.0, (r[1] + l[1]) / 2.0])

    # ------------------------------------------------------------ builders
    @classmethod
    def from_steps(
        cls,
        n_steps: int,
        step_length: float = 0.2 / 3,
        step_width: float = HIP_SPACING,
        turn: float = 0.0,
        ssp: float = 1.0,
        dsp: float = 2.0,
        initial_dsp: float | None = None,
        final_dsp: float | None = None,
        com_height: float = 0.78,
        step_height: float = 0.04,
        initial_hold: float = 1.0,
        final_hold: float = 1.0,
        first_side: Side = "right",
        start: tuple = (0.0, 0.0, 0.0),
    ) -> FootstepPlan:
        """A walk of ``n_steps`` footsteps along a path of constant curvature.

        The path's centre pose advances by ``step_length`` (m) and turns by ``turn``
        (rad) per footstep; footstep k < n lands k·step_length along it, at
        ``step_width``/2 (m) to its side; the last footstep closes the feet side by
        side. ``first_side`` swings first; ``start`` = (x, y, yaw) of the middle of the
        initial feet. initial_dsp / final_dsp default to ``dsp``. E.g. the paper:
        ``from_steps(4, 0.2 / 3)`` → R 0.0667, L 0.1333, R 0.20, L 0.20.
        """
        if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
            raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
        check_side("first_side", first_side)
        step_length = number("step_length", step_length)
        step_width = number("step_width", step_width, positive=True)
        turn = number("turn", turn)
        x, y, th = pose3("start", start)

        def foot(side, cx, cy, cth):
            sgn = -1.0 if side == "right" else 1.0
            return (cx - sgn * step_width / 2 * math.sin(cth), cy + sgn * step_width / 2 * math.cos(cth), cth)

        init = {s: foot(s, x, y, th) for s in SIDES}
        steps = []
        side = first_side
        for _k in range(1, n_steps):
            heading = th + turn / 2.0
            x, y, th = x + step_length * math.cos(heading), y + step_length * math.sin(heading), th + turn
            steps.append(Footstep(side, *foot(side, x, y, th)))
            side = other_side(side)
        steps.append(Footstep(side, *foot(side, x, y, th)))  # close the feet
        return cls(
            steps=steps,
            initial_right=init["right"],
            initial_left=init["left"],
            ssp=ssp,
            dsp=dsp,
            initial_dsp=dsp if initial_dsp is None else initial_dsp,
            final_dsp=dsp if final_dsp is None else final_dsp,
            com_height=com_height,
            step_height=step_height,
            initial_hold=initial_hold,
            final_hold=final_hold,
        )

    @classmethod
    def paper(cls) -> FootstepPlan:
        """The paper's plan: 4 footsteps over 0.20 m (R 0.0667, L 0.1333, R 0.20, L 0.20),
        feet 0.17 m apart, SSP 1 s, DSP 2 s (also the first and last transfers),
        COM height 0.78 m, 1 s standing before and after. Duration 16 s."""
        return cls.from_steps(4, 0.2 / 3, HIP_SPACING, 0.0, ssp=1.0, dsp=2.0, com_height=0.78)

    # ------------------------------------------------------------ files
    def to_dict(self) -> dict:
        return {
            "ssp": self.ssp,
            "dsp": self.dsp,
            "initial_dsp": self.initial_dsp,
            "final_dsp": self.final_dsp,
            "com_height": self.com_height,
            "step_height": self.step_height,
            "initial_hold": self.initial_hold,
            "final_hold": self.final_hold,
            "initial_right": list(self.initial_right),
            "initial_left": list(self.initial_left),
            "steps": [{"side": s.side, "x": s.x, "y": s.y, "yaw": s.yaw} for s in self.steps],
        }

    @classmethod
    def from_dict(cls, data: dict) -> FootstepPlan:
        """From ``to_dict``'s layout (explicit ``steps``), or from the keyword arguments
        of ``from_steps`` (``n_steps`` ...), or {"preset": "paper"}."""
        if not isinstance(data, dict):
            raise ValueError(f"a footstep plan must be a table/dict, got {type(data).__name__}")
        if "preset" in data:
            if data["preset"] != "paper" or len(data) != 1:
                raise ValueError(f"the only plan preset is 'paper' (alone), got {data!r}")
            return cls.paper()
        if "n_steps" in data:
            import inspect

            allowed = set(inspect.signature(cls.from_steps).parameters)
            unknown = set(data) - allowed
            if unknown:
                raise ValueError(f"unknown plan keys {sorted(unknown)}; allowed with n_steps: {sorted(allowed)}")
            return cls.from_steps(**data)
        unknown = set(data) - set(_PLAN_KEYS)
        if unknown:
            raise ValueError(f"unknown plan keys {sorted(unknown)}; allowed: {list(_PLAN_KEYS)}")
        if "steps" not in data:
            raise ValueError("a footstep plan needs 'steps' (a list of {side, x, y, yaw}) or 'n_steps'")
        return cls(**data)

    def save(self, path) -> Path:
        """Write to ``path`` (.toml or .json), atomically."""
        path = Path(path)
        if path.suffix == ".toml":
            import tomli_w

            text = tomli_w.dumps(self.to_dict())
        elif path.suffix == ".json":
            text = json.dumps(self.to_dict(), indent=2)
        else:
            raise ValueError(f"a plan file must end in .toml or .json, got {path.name!r}")
        return write_text(path, text)

    @classmethod
    def load(cls, path) -> FootstepPlan:
        """Read a .toml or .json plan file (layouts of ``from_dict``)."""
        path = Path(path)
        if path.suffix not in (".toml", ".json"):
            raise ValueError(f"a plan file must end in .toml or .json, got {path.name!r}")
        try:
            raw = path.read_bytes()
        except OSError as exc:
            raise ValueError(f"cannot read plan file {path}: {exc.strerror}") from None
        try:
            if path.suffix == ".toml":
                if sys.version_info >= (3, 11):
                    import tomllib
                else:  # Python 3.10: the tomli backport
                    import tomli as tomllib

                data = tomllib.loads(raw.decode())
            else:
                data = json.loads(raw)
        except Exception as exc:  # noqa: BLE001 - parse errors of either format
            raise ValueError(f"{path}: not a valid {path.suffix[1:].upper()} file: {exc}") from None
        if isinstance(data, dict) and "plan" in data and len(data) == 1:
            data = data["plan"]
        try:
            return cls.from_dict(data)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{path}: {exc}") from None
