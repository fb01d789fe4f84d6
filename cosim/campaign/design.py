"""The runs of a campaign: samples of the factors, crossed with scenarios, modes, soles.

- ``grid``: every combination of the factors' levels (``itertools.product``, the
  first factor varying slowest).
- ``lhs``: a Latin hypercube of ``samples`` points in as many dimensions as factors
  (``scipy.stats.qmc.LatinHypercube``, seeded by the spec's ``seed``): each factor's
  range, or its list of levels, is cut into ``samples`` equal strata and each
  stratum is drawn once. A range ``[lo, hi]`` maps u in [0, 1) to ``lo + u (hi - lo)``,
  an integer range to ``lo + floor(u (hi - lo + 1))`` (both ends included), levels to
  ``levels[floor(u n)]`` (each level drawn equally often, to within one).

Every sample is run for every scenario × mode × sole ("compared on the same
samples"). A run's id is a hash of what the run computes — the scenario's content,
mode, sole and factor values — so the same run has the same id in any campaign,
and an edited scenario file makes new runs.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import asdict, dataclass

from cosim.campaign import factors as fx
from cosim.campaign.spec import CampaignSpec


@dataclass(frozen=True)
class RunTask:
    """One run: ``params`` (factor -> value) of sample ``sample`` on ``scenario``."""

    run_id: str
    sample: int
    scenario: str  # the spec's reference (name or path as written)
    scenario_ref: str  # as load_scenario takes it
    mode: str
    sole: str
    params: dict
    controller: str = "default"  # as controller_preset takes it

    def to_dict(self) -> dict:
        return asdict(self)


def _lhs_unit(d: int, n: int, seed: int):
    from scipy.stats import qmc

    try:
        sampler = qmc.LatinHypercube(d=d, rng=seed)
    except TypeError:  # scipy < 1.15 names it seed
        sampler = qmc.LatinHypercube(d=d, seed=seed)
    return sampler.random(n)


def samples(spec: CampaignSpec) -> list[dict]:
    """The factor values of every sample, in order."""
    if spec.design == "grid":
        if not spec.factors:
            return [{}]
        names = [f.name for f in spec.factors]
        return [dict(zip(names, combo)) for combo in itertools.product(*(f.levels for f in spec.factors))]
    assert spec.samples is not None  # load_spec requires samples for lhs
    if not spec.factors:
        return [{} for _ in range(spec.samples)]
    u = _lhs_unit(len(spec.factors), spec.samples, spec.seed)
    out = []
    for row in u:
        values = {}
        for f, x in zip(spec.factors, row):
            x = float(x)
            if f.levels is not None:
                values[f.name] = f.levels[min(int(math.floor(x * len(f.levels))), len(f.levels) - 1)]
            elif f.integer:
                lo, hi = int(f.range[0]), int(f.range[1])
                values[f.name] = min(lo + int(math.floor(x * (hi - lo + 1))), hi)
            else:
                lo, hi = f.range
                values[f.name] = lo + x * (hi - lo)
            values[f.name] = fx.check_value(f.name, values[f.name])
        out.append(values)
    return out


def scenario_digest(scenario) -> str:
    """A hash of what a scenario makes the simulation do (its fields, not its path)."""
    d = {k: v for k, v in asdict(scenario).items() if k not in ("path", "description")}
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


def run_id(scenario, mode: str, sole: str, params: dict, controller: str = "default") -> str:
    """The id of a run: a hash of its scenario's content, mode, sole, controller preset
    and the factor values that apply to it."""
    applied = {k: v for k, v in params.items() if fx.applies(k, scenario)}
    key = {
        "scenario": scenario_digest(scenario),
        "mode": mode,
        "sole": sole,
        "params": {k: fx.check_value(k, v) for k, v in sorted(applied.items())},
    }
    if controller != "default":  # the default preset keeps the ids it always had
        key["controller"] = _controller_key(controller)
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:20]


def _controller_key(controller: str) -> str:
    """A preset name as it is; a configuration file by its contents (not its path)."""
    if controller.endswith(".toml"):
        from pathlib import Path

        return hashlib.sha256(Path(controller).read_bytes()).hexdigest()[:16]
    return controller


def runs(spec: CampaignSpec, scenarios=None) -> list[RunTask]:
    """Every run of the campaign (sample-major order: a partial campaign has whole
    samples). ``scenarios``: the loaded scenarios (default: loaded from the spec)."""
    scenarios = spec.load_scenarios() if scenarios is None else scenarios
    refs = spec.scenario_refs()
    out = []
    seen = set()
    ctl = spec.controller_ref()
    for i, params in enumerate(samples(spec)):
        for name, ref, sc in zip(spec.scenarios, refs, scenarios):
            for mode in spec.modes:
                for sole in spec.soles:
                    rid = run_id(sc, mode, sole, params, ctl)
                    if rid in seen:  # e.g. a terrain factor on flat ground: the same walk again
                        continue
                    seen.add(rid)
                    out.append(RunTask(rid, i, name, ref, mode, sole, dict(params), ctl))
    return out
