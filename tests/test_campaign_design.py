"""cosim.campaign.design: grid and Latin-hypercube samples, runs, run ids."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from cosim.campaign.design import run_id, runs, samples
from cosim.campaign.spec import load_spec, spec_from_dict
from cosim.scenario import load_scenario
from walking_control.config import PRESETS_DIR


def _spec(
    tmp_path,
    factors: dict,
    design="lhs",
    samples_=12,
    seed=0,
    scenarios=("paper_gravel",),
    modes=("closed_loop",),
    name="case",
):
    d = {"name": name, "scenarios": list(scenarios), "modes": list(modes), "design": design, "factors": factors}
    if design == "lhs":
        d.update(samples=samples_, seed=seed)
    return spec_from_dict(d, path=tmp_path / f"{name}.toml")


def test_grid_is_every_combination_in_order(tmp_path):
    spec = _spec(
        tmp_path, {"payload": {"levels": [0.0, 2.0]}, "push_phase": {"levels": ["ssp", "dsp", 0.25]}}, design="grid"
    )
    got = samples(spec)
    assert got == [{"payload": p, "push_phase": ph} for p in (0.0, 2.0) for ph in ("ssp", "dsp", 0.25)]


def test_lhs_strata_bounds_and_seed(tmp_path):
    """Each factor: one draw per 1/n stratum of its range; integer ranges include both
    ends; levels drawn equally often; the sampler's seed fixes the samples."""
    n = 40
    f = {
        "payload": {"range": [0.0, 4.0]},
        "terrain_seed": {"range": [10, 19]},
        "push_direction": {"levels": [0.0, 90.0, 180.0, 270.0]},
        "push_impulse": {"range": [1.0, 5.0]},
    }
    s = samples(_spec(tmp_path, f, samples_=n, seed=5))
    assert len(s) == n
    u = np.array([x["payload"] for x in s]) / 4.0
    assert sorted(np.floor(u * n).astype(int)) == list(range(n))  # Latin: one per stratum
    seeds = [x["terrain_seed"] for x in s]
    assert all(isinstance(v, int) for v in seeds) and min(seeds) == 10 and max(seeds) == 19
    assert max(Counter(seeds).values()) - min(Counter(seeds).values()) <= 1
    assert Counter(x["push_direction"] for x in s) == {0.0: 10, 90.0: 10, 180.0: 10, 270.0: 10}
    imp = np.array([x["push_impulse"] for x in s])
    assert imp.min() >= 1.0 and imp.max() <= 5.0
    assert abs(np.corrcoef(u, imp)[0, 1]) < 0.5  # the dimensions are not tied to each other
    assert samples(_spec(tmp_path, f, samples_=n, seed=5)) == s
    assert samples(_spec(tmp_path, f, samples_=n, seed=6)) != s


def test_runs_cross_samples_with_scenarios_modes_soles(tmp_path):
    spec = _spec(
        tmp_path,
        {"noise_seed": {"range": [0, 1000]}, "terrain_seed": {"range": [0, 1000]}},
        samples_=5,
        scenarios=("paper_flat", "paper_gravel"),
        modes=("closed_loop", "rigid"),
    )
    rs = runs(spec)
    assert len(rs) == 5 * 2 * 2
    assert [r.sample for r in rs] == sorted(r.sample for r in rs)  # whole samples first
    assert len({r.run_id for r in rs}) == len(rs)
    by = {(r.sample, r.scenario, r.mode): r for r in rs}
    assert by[(0, "paper_flat", "closed_loop")].params == by[(0, "paper_flat", "rigid")].params  # same samples
    assert runs(spec)[3].run_id == rs[3].run_id  # stable


def test_flat_walks_that_repeat_are_run_once(tmp_path):
    """On flat ground a terrain seed changes nothing: two samples differing only there are one walk."""
    spec = _spec(
        tmp_path,
        {"terrain_seed": {"levels": [1, 2]}, "noise_seed": {"levels": [0]}},
        design="grid",
        scenarios=("paper_flat", "paper_gravel"),
    )
    rs = runs(spec)
    assert Counter(r.scenario for r in rs) == {"paper_flat": 1, "paper_gravel": 2}


def test_run_id_is_what_the_run_computes(tmp_path):
    sc = load_scenario("paper_gravel")
    a = run_id(sc, "closed_loop", "bed", {"payload": 1.0, "noise_seed": 2})
    assert a == run_id(sc, "closed_loop", "bed", {"noise_seed": 2, "payload": 1})  # order, int/float
    assert a != run_id(sc, "open_loop", "bed", {"payload": 1.0, "noise_seed": 2})
    assert a != run_id(sc.with_terrain_seed(5), "closed_loop", "bed", {"payload": 1.0, "noise_seed": 2})
    flat = load_scenario("paper_flat")
    assert run_id(flat, "rigid", "bed", {"terrain_seed": 4}) == run_id(flat, "rigid", "bed", {})
    # the controller preset is part of what is computed; the default keeps its old ids
    assert a == run_id(sc, "closed_loop", "bed", {"payload": 1.0, "noise_seed": 2}, "default")
    paper = run_id(sc, "closed_loop", "bed", {"payload": 1.0, "noise_seed": 2}, "paper")
    assert paper != a
    f = tmp_path / "mine.toml"
    f.write_text((PRESETS_DIR / "paper.toml").read_text())
    mine = run_id(sc, "closed_loop", "bed", {"payload": 1.0, "noise_seed": 2}, str(f))
    assert mine not in (a, paper)
    g = tmp_path / "other_name.toml"
    g.write_text(f.read_text())  # the same configuration under another name: the same run
    assert run_id(sc, "closed_loop", "bed", {"payload": 1.0, "noise_seed": 2}, str(g)) == mine


def test_paper_twins_run_the_same_samples():
    """gravel_seeds_paper / ablation_paper: the closed-loop runs of their default twins,
    sample for sample, with the paper's preset."""
    for name in ("gravel_seeds", "ablation"):
        a = [r for r in runs(load_spec(name)) if r.mode == "closed_loop"]
        b = runs(load_spec(name + "_paper"))
        assert [(r.sample, r.scenario, r.params) for r in a] == [(r.sample, r.scenario, r.params) for r in b]
        assert {r.controller for r in b} == {"paper"} and {r.controller for r in a} == {"default"}
        assert not {r.run_id for r in a} & {r.run_id for r in b}


@pytest.mark.parametrize("name, per_cell", [("gravel_seeds", 100), ("ablation", 20)])
def test_shipped_designs(name, per_cell):
    spec = load_spec(name)
    rs = runs(spec)
    cells = Counter((r.scenario, r.mode, r.sole) for r in rs)
    assert min(cells.values()) >= per_cell
    gravel = [r for r in rs if r.scenario != "paper_flat"]
    beds = {(r.scenario, r.params["terrain_seed"]) for r in gravel}
    assert len(beds) >= per_cell * len({r.scenario for r in gravel})  # distinct stone beds
