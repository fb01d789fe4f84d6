"""Campaign specifications: which walks, under which factors, in which design.

A campaign is a TOML file (shipped ones in ``data/campaigns/``, or any path)::

    name = "gravel_seeds"              # must match the file name
    description = "free text"
    scenario = "gravel_8_steps"        # shipped scenario name or a .toml path
                                       # (relative to this file); or a list:
    # scenarios = ["paper_flat", "paper_gravel"]
    modes = ["closed_loop"]            # controller modes, compared on the same samples
    soles = ["bed"]                    # simulated soles (bed, rigid, ffrf, modal)
    controller = "default"             # controller preset (default, paper) or a .toml
                                       # configuration (relative to this file)
    design = "lhs"                     # "grid": every combination of the levels;
                                       # "lhs": a Latin hypercube (scipy.stats.qmc)
    samples = 100                      # lhs: number of samples (grid: not allowed)
    seed = 0                           # lhs: the sampler's seed

    [factors]                          # each optional (cosim.campaign.factors)
    terrain_seed = { range = [0, 1000000], integer = true }
    noise_seed   = { levels = [0, 1, 2] }

A factor has ``levels = [...]`` (any design) or ``range = [lo, hi]`` with
``lo < hi`` (lhs only; ``integer = true`` draws integers in [lo, hi]; integer
factors such as the seeds are always drawn as integers). Every run is one sample
× one scenario × one mode × one sole, with the campaign's one controller preset (two
campaigns that differ only in ``controller`` run the same samples, so their tables
compare the presets run for run).

Every mistake raises a one-line ``ValueError`` naming the file, the key and what is
allowed: an unknown key or factor, a reversed range, a value out of the factor's
bounds, a name that is not the file name, a factor that applies to none of the
scenarios, an unknown scenario, mode or sole.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.campaign import factors as fx
from sole_fem.toml_file import read_toml, shipped_names, shipped_toml

CAMPAIGN_DIR = Path(__file__).resolve().parents[2] / "data" / "campaigns"
DESIGNS = ("grid", "lhs")
#: larger campaigns are refused (a typo in a grid should not mean a year of walks)
MAX_RUNS = 100_000
_TOP_KEYS = (
    "name",
    "description",
    "scenario",
    "scenarios",
    "modes",
    "soles",
    "controller",
    "design",
    "samples",
    "seed",
    "factors",
)
_FACTOR_KEYS = ("levels", "range", "integer")


@dataclass(frozen=True)
class FactorSpec:
    """One varied factor: ``levels`` (tuple) or ``range`` (lo, hi)."""

    name: str
    levels: tuple | None = None
    range: tuple | None = None
    integer: bool = False

    def to_dict(self) -> dict:
        if self.levels is not None:
            return {"levels": list(self.levels)}
        assert self.range is not None  # a factor has levels or a range (load_spec)
        return {"range": list(self.range), "integer": self.integer}


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign (see the module docstring)."""

    name: str
    description: str
    scenarios: tuple  # as written (shipped names, or paths as given)
    modes: tuple
    soles: tuple
    design: str
    samples: int | None
    seed: int
    factors: tuple  # of FactorSpec, in file order
    path: Path | None = field(default=None, compare=False)
    controller: str = "default"  # a preset name, or a .toml path as written

    def scenario_refs(self) -> list[str]:
        """Each scenario as ``load_scenario`` finds it: a shipped name, or a path
        (relative paths are relative to the spec's folder)."""
        return [resolve_scenario_ref(s, self.path) for s in self.scenarios]

    def controller_ref(self) -> str:
        """The controller as ``walking_control.config.controller_preset`` takes it: a
        preset name as it is, a path relative to the spec's folder."""
        c = self.controller
        if c.endswith(".toml") and self.path is not None and not Path(c).is_absolute():
            return str((Path(self.path).parent / c).resolve())
        return c

    def load_scenarios(self) -> list:
        """The ``cosim.scenario.Scenario`` objects, in order."""
        from cosim.scenario import load_scenario

        where = _where(self.path, self.name)
        out = []
        for ref in self.scenario_refs():
            try:
                out.append(load_scenario(ref))
            except ValueError as exc:
                raise ValueError(f"{where}: scenario: {exc}") from None
        return out

    def to_dict(self) -> dict:
        """The spec as a TOML-ready dict (what a copy of the file would say)."""
        d: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "scenarios": list(self.scenarios),
            "modes": list(self.modes),
            "soles": list(self.soles),
            "controller": self.controller,
            "design": self.design,
        }
        if self.design == "lhs":
            d["samples"] = self.samples
            d["seed"] = self.seed
        d["factors"] = {f.name: f.to_dict() for f in self.factors}
        return d


def _where(path: Path | None, name: str | None = None) -> str:
    return str(path) if path is not None else f"campaign {name!r}" if name else "campaign"


def resolve_scenario_ref(ref: str, spec_path: Path | None) -> str:
    """A scenario reference of a spec as ``load_scenario`` takes it: a shipped name
    as it is, a path (``.toml`` or with a ``/``) relative to the spec's folder."""
    if ref.endswith(".toml") or "/" in ref:
        p = Path(ref)
        if not p.is_absolute() and spec_path is not None:
            p = Path(spec_path).parent / p
        return str(p)
    return ref


def list_campaigns() -> list[str]:
    """Names of the campaigns shipped in ``data/campaigns/``."""
    return shipped_names(CAMPAIGN_DIR)


def spec_path(name: str) -> Path:
    """Path of a shipped campaign by name, or of a file given by path."""
    return shipped_toml(name, CAMPAIGN_DIR, "campaign")


def load_spec(name_or_path) -> CampaignSpec:
    """Load and validate a campaign by shipped name or by path."""
    path = spec_path(str(name_or_path))
    return spec_from_dict(read_toml(path), path=path)


def _str_list(where: str, key: str, value, allowed=None) -> tuple:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items or not all(isinstance(v, str) and v for v in items):
        raise ValueError(f"{where}: {key} must be a non-empty list of names")
    if len(set(items)) != len(items):
        raise ValueError(f"{where}: {key} lists a name twice: {items!r}")
    for v in items:
        if allowed is not None and v not in allowed:
            raise ValueError(f"{where}: {key}: {v!r} is unknown; allowed: {', '.join(allowed)}")
    return tuple(items)


def _int(where: str, key: str, value, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise ValueError(f"{where}: {key} = {value!r} is invalid; allowed: an integer >= {low}")
    return int(value)


def _factor(where: str, name: str, table) -> FactorSpec:
    at = f"[factors] {name}"
    if name not in fx.FACTORS:
        raise fx.unknown_factor_error(name, f"{where}: [factors]")
    if not isinstance(table, dict):
        raise ValueError(f"{where}: {at} must be a table {{ levels = [...] }} or {{ range = [lo, hi] }}")
    for key in table:
        if key not in _FACTOR_KEYS:
            raise ValueError(f"{where}: {at}: key {key!r} is unknown; allowed keys: {', '.join(_FACTOR_KEYS)}")
    if ("levels" in table) == ("range" in table):
        raise ValueError(f"{where}: {at} needs exactly one of levels = [...] or range = [lo, hi]")
    factor = fx.FACTORS[name]
    integer = table.get("integer", factor.integer)
    if not isinstance(integer, bool):
        raise ValueError(f"{where}: {at}: integer = {integer!r} is invalid; allowed: true or false")
    if factor.integer and not integer:
        raise ValueError(f"{where}: {at}: integer = false is invalid; {name} takes integers only")
    if "levels" in table:
        if "integer" in table:
            raise ValueError(f"{where}: {at}: integer goes with range, not with levels")
        levels = table["levels"]
        if not isinstance(levels, list) or not levels:
            raise ValueError(f"{where}: {at}: levels must be a non-empty list")
        values = tuple(fx.check_value(name, v, f"{where}: {at}") for v in levels)
        if len(set(values)) != len(values):
            raise ValueError(f"{where}: {at}: levels lists a value twice: {levels!r}")
        return FactorSpec(name, levels=values)
    rng = table["range"]
    if not (
        isinstance(rng, list)
        and len(rng) == 2
        and all(isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) for v in rng)
    ):
        raise ValueError(f"{where}: {at}: range = {rng!r} is invalid; allowed: [lo, hi], two numbers")
    lo, hi = (fx.check_value(name, v, f"{where}: {at}") for v in rng)
    if isinstance(lo, str) or isinstance(hi, str):
        raise ValueError(f"{where}: {at}: range = {rng!r} is invalid; allowed: [lo, hi], two numbers")
    if not lo < hi:
        raise ValueError(f"{where}: {at}: range = {rng!r} is reversed or empty; allowed: [lo, hi] with lo < hi")
    if integer and not (float(lo).is_integer() and float(hi).is_integer()):
        raise ValueError(f"{where}: {at}: an integer range needs integer ends, got {rng!r}")
    return FactorSpec(name, range=(lo, hi), integer=integer)


def spec_from_dict(data: dict, path: Path | None = None) -> CampaignSpec:
    """Validate a parsed campaign table (see the module docstring)."""
    from cosim.scenario import MODES, SOLE_KINDS

    where = _where(path)
    if not isinstance(data, dict):
        raise ValueError(f"{where}: a campaign must be a TOML table")
    for key in data:
        if key not in _TOP_KEYS:
            raise ValueError(f"{where}: key {key!r} is unknown; allowed keys: {', '.join(_TOP_KEYS)}")
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise ValueError(f"{where}: name must be a non-empty string")
    if path is not None and Path(path).stem != name:
        raise ValueError(f"{where}: name = {name!r} must match the file name {Path(path).stem!r}")
    where = _where(path, name)
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ValueError(f"{where}: description must be a string")
    if ("scenario" in data) == ("scenarios" in data):
        raise ValueError(f'{where}: give exactly one of scenario = "NAME" or scenarios = [...]')
    key = "scenario" if "scenario" in data else "scenarios"
    if key == "scenario" and not isinstance(data[key], str):
        raise ValueError(f"{where}: scenario must be a scenario name or path (or use scenarios = [...])")
    scenarios = _str_list(where, key, data[key])
    modes = _str_list(where, "modes", data.get("modes", ["closed_loop"]), MODES)
    soles = _str_list(where, "soles", data.get("soles", ["bed"]), SOLE_KINDS)
    controller = data.get("controller", "default")
    if not isinstance(controller, str) or not controller:
        raise ValueError(f"{where}: controller must be a preset name or a .toml file, got {controller!r}")
    design = data.get("design")
    if design not in DESIGNS:
        raise ValueError(f"{where}: design = {design!r} is invalid; allowed: {', '.join(DESIGNS)}")
    samples = None
    if design == "lhs":
        if "samples" not in data:
            raise ValueError(f'{where}: design = "lhs" needs samples = N (an integer >= 1)')
        samples = _int(where, "samples", data["samples"], 1)
    elif "samples" in data or "seed" in data:
        raise ValueError(
            f'{where}: samples and seed are for design = "lhs"; a grid runs every combination of the levels'
        )
    seed = _int(where, "seed", data.get("seed", 0), 0)
    table = data.get("factors", {})
    if not isinstance(table, dict):
        raise ValueError(f"{where}: [factors] must be a table")
    factors = tuple(_factor(where, n, t) for n, t in table.items())
    if design == "grid":
        for f in factors:
            if f.levels is None:
                raise ValueError(f"{where}: [factors] {f.name}: a grid needs levels = [...], not a range")
    spec = CampaignSpec(
        name=name,
        description=description,
        scenarios=scenarios,
        modes=modes,
        soles=soles,
        design=design,
        samples=samples,
        seed=seed,
        factors=factors,
        path=Path(path) if path is not None else None,
        controller=controller,
    )
    from walking_control.config import controller_preset

    try:
        controller_preset(spec.controller_ref())
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None
    _check_against_scenarios(spec, where)
    n = n_runs(spec)
    if n > MAX_RUNS:
        raise ValueError(f"{where}: the design has {n} runs; allowed: at most {MAX_RUNS}")
    return spec


def n_samples(spec: CampaignSpec) -> int:
    if spec.design == "lhs":
        assert spec.samples is not None  # load_spec requires samples for lhs
        return spec.samples
    n = 1
    for f in spec.factors:
        n *= len(f.levels)
    return n


def n_runs(spec: CampaignSpec) -> int:
    return n_samples(spec) * len(spec.scenarios) * len(spec.modes) * len(spec.soles)


def _check_against_scenarios(spec: CampaignSpec, where: str) -> None:
    scenarios = spec.load_scenarios()
    for f in spec.factors:
        if not any(fx.applies(f.name, sc) for sc in scenarios):
            raise ValueError(
                f"{where}: [factors] {f.name} applies to gravel only, and every scenario of this campaign is flat"
            )
    for f in spec.factors:  # each level / range end on each scenario (e.g. stone_max >= stone_min)
        for value in f.levels if f.levels is not None else f.range:
            for sc in scenarios:
                if fx.applies(f.name, sc):
                    try:
                        fx.walk_arguments({f.name: value}, sc)["perturbation"].apply_to_scenario(sc)
                    except ValueError as exc:
                        raise ValueError(f"{where}: [factors] {f.name}: {exc}") from None
    names = {f.name for f in spec.factors}
    if "sole_stiffness_scale" in names and "rigid" in spec.soles:
        raise ValueError(f"{where}: [factors] sole_stiffness_scale scales a foam sole; soles must not include rigid")
