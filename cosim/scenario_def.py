"""A validated scenario (``Scenario``, read by ``cosim.scenario``) and what it builds:
the plan, terrain, sole model, sensor noise and servo gains of a walk. The builders
import walking_control / sole_fem / cosim physics lazily, so loading a scenario stays
cheap.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from cosim.scenario_schema import SOLE_KINDS, gravel_kwargs, plank_kwargs
from sole_fem.errors import InputError

__all__ = ["Scenario"]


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
        """Where the scenario came from, for error messages (its file, or its name)."""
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
                return ground.GravelGround(**gravel_kwargs(p))
            return ground.PlankToGravel.make(**plank_kwargs(p))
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
            raise InputError(
                f"{self._where()}: [sole] model = {self.sole_model!r} is a folder; allowed: "
                '"default" or a SoleModel JSON file (softsole stiffness --out FILE)'
            )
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
        """``cosim.servos.ServoGains`` from the [servo] table (None: simulator defaults)."""
        if not self.servo:
            return None
        from cosim.servos import ServoGains

        try:
            return ServoGains(**self.servo)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{self._where()}: [servo] {exc}") from exc

    @property
    def terrain_seed(self) -> int | None:
        """The gravel's packing seed (None on flat ground)."""
        return None if self.terrain_kind == "flat" else int(self.terrain.get("seed", 0))

    def with_terrain_seed(self, seed: int) -> Scenario:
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

    def with_overrides(self, **changes) -> Scenario:
        """A copy with some fields replaced (e.g. ``sole="rigid"``), validated."""
        if "sole" in changes and changes["sole"] not in SOLE_KINDS:
            raise ValueError(f"sole {changes['sole']!r} is unknown; allowed: {', '.join(SOLE_KINDS)}")
        return replace(self, **changes)
