"""cosim.campaign.factors: checked values, walk arguments, and commands that repeat a run."""

from __future__ import annotations

import shlex

import pytest

from cosim import cli
from cosim.campaign import factors as fx
from cosim.perturbation import Perturbation
from cosim.scenario import load_scenario

ALL = {
    "terrain_seed": 912345,
    "noise_seed": 17,
    "stone_max": 0.0173,
    "push_impulse": 7.123456789012345,
    "push_direction": 135.0,
    "push_phase": 0.3141592653589793,
    "sole_stiffness_scale": 0.61,
    "tp_scale": 1.4142135623730951,
    "payload": 2.5,
    "joint_stiffness_scale": 1.75,
    "ft_bias": -3.25,
}


def test_every_perturbation_field_is_a_factor():
    from cosim.perturbation import FIELDS

    assert set(FIELDS) | {"terrain_seed", "noise_seed"} == set(fx.NAMES)


@pytest.mark.parametrize(
    "name, value, msg",
    [
        ("noise_seed", -1, "noise_seed = -1 is invalid; allowed: an integer in [0, 2^63 - 1]"),
        ("terrain_seed", 1.5, "terrain_seed = 1.5 is invalid; allowed: an integer"),
        ("payload", 30, "payload = 30 is invalid; allowed: a number in [0, 20] kg"),
        ("gravity", 1.0, "factor 'gravity' is unknown; allowed factors: terrain_seed, noise_seed"),
    ],
)
def test_bad_values(name, value, msg):
    with pytest.raises(ValueError) as info:
        fx.check_value(name, value, "here")
    assert str(info.value) == f"here: {msg}" or str(info.value).startswith(f"here: {msg}")


def test_values_are_normalized():
    assert fx.check_value("terrain_seed", 4.0) == 4 and isinstance(fx.check_value("terrain_seed", 4.0), int)
    assert fx.check_value("payload", 2) == 2.0 and isinstance(fx.check_value("payload", 2), float)
    assert fx.check_value("push_phase", "dsp") == "dsp"


def test_walk_arguments_and_flat_ground():
    gravel, flat = load_scenario("paper_gravel"), load_scenario("paper_flat")
    args = fx.walk_arguments(ALL, gravel)
    assert args["seed"] == 17 and args["terrain_seed"] == 912345
    p = args["perturbation"]
    assert isinstance(p, Perturbation) and p.push_impulse == ALL["push_impulse"] and p.stone_max == 0.0173
    args = fx.walk_arguments(ALL, flat)  # the terrain factors do not apply on flat ground
    assert args["terrain_seed"] is None and args["perturbation"].stone_max is None
    assert not fx.applies("terrain_seed", flat) and fx.applies("payload", flat)
    assert not fx.applies_row("stone_max", {"terrain": "flat"}) and fx.applies_row("stone_max", {"terrain": "gravel"})


@pytest.mark.parametrize("scenario", ["paper_gravel", "paper_flat"])
def test_walk_command_repeats_the_run_exactly(scenario):
    """The command parses with ``softsole walk``'s own parser into the very seeds and
    perturbation of the run (floats round-trip bit for bit)."""
    from cosim.walk_cli import walk_perturbation

    sc = load_scenario(scenario)
    cmd = fx.walk_command(scenario, "open_loop", "bed", ALL, sc)
    argv = shlex.split(cmd)
    assert argv[:2] == ["softsole", "walk"]
    args = cli.build_parser().parse_args(argv[1:])
    want = fx.walk_arguments(ALL, sc)
    assert (args.scenario, args.mode, args.sole) == (scenario, "open_loop", "bed")
    assert args.seed == want["seed"] and args.terrain_seed == want["terrain_seed"]
    assert walk_perturbation(args.factors) == want["perturbation"]
    assert args.controller in (None, "default")
    args = cli.build_parser().parse_args(
        shlex.split(fx.walk_command(scenario, "closed_loop", "bed", ALL, sc, "paper"))[1:]
    )
    assert args.controller == "paper"


def test_parse_set():
    assert fx.parse_set("push_phase=ssp") == ("push_phase", "ssp")
    assert fx.parse_set(" payload = 1.5 ") == ("payload", 1.5)
    assert fx.parse_set("tp_scale=" + fx.format_value(0.1 + 0.2)) == ("tp_scale", 0.1 + 0.2)
    for bad, msg in (
        ("payload=heavy", "payload = 'heavy' is invalid; allowed: a number"),
        ("push_phase=swing", "allowed: a number or ssp or dsp"),
        ("=3", "NAME=VALUE"),
        ("tp_scale=inf", "allowed: a finite number"),
    ):
        with pytest.raises(ValueError, match=msg):
            fx.parse_set(bad)
