"""cosim.campaign.spec: the shipped campaigns load; every mistake is a clear one-line error."""

from __future__ import annotations

import pytest

from cosim import cli
from cosim.campaign.spec import MAX_RUNS, list_campaigns, load_spec, n_runs, spec_from_dict
from walking_control.config import PRESETS_DIR as CONTROLLERS

GOOD = """name = "{name}"
scenario = "paper_gravel"
modes = ["closed_loop", "open_loop"]
soles = ["bed"]
design = "lhs"
samples = 10
seed = 3

[factors]
terrain_seed = {{ range = [0, 1000], integer = true }}
noise_seed = {{ levels = [0, 1, 2] }}
"""


def _write(tmp_path, text, name="case"):
    p = tmp_path / f"{name}.toml"
    p.write_text(text.format(name=name) if "{name}" in text else text)
    return p


def test_shipped_campaigns():
    names = set(list_campaigns())
    assert {"smoke", "gravel_seeds", "ablation", "mismatch", "push_envelope"} <= names
    for name in names:
        spec = load_spec(name)
        assert spec.name == name and spec.path.stem == name
    g = load_spec("gravel_seeds")
    assert g.scenarios == ("gravel_8_steps",) and g.modes == ("closed_loop",) and g.samples >= 100
    a = load_spec("ablation")
    assert set(a.modes) == {"closed_loop", "open_loop", "rigid"} and a.samples >= 20
    assert set(a.scenarios) == {"paper_flat", "paper_gravel"}
    m = {f.name: f for f in load_spec("mismatch").factors}
    assert m["sole_stiffness_scale"].range == (0.5, 1.5) and m["tp_scale"].range == (0.5, 1.5)
    assert m["payload"].range == (0.0, 4.0) and m["joint_stiffness_scale"].range == (0.5, 2.0)
    p = load_spec("push_envelope")
    assert {f.name for f in p.factors} >= {"push_direction", "push_phase", "push_impulse"}
    assert set(p.modes) == {"closed_loop", "open_loop"} and p.scenarios == ("paper_flat",)
    assert n_runs(load_spec("smoke")) == 4


def test_good_spec(tmp_path):
    spec = load_spec(_write(tmp_path, GOOD))
    assert spec.design == "lhs" and spec.samples == 10 and spec.seed == 3
    assert [f.name for f in spec.factors] == ["terrain_seed", "noise_seed"]
    assert spec.factors[0].range == (0, 1000) and spec.factors[0].integer
    assert spec.factors[1].levels == (0, 1, 2)
    assert n_runs(spec) == 20
    again = spec_from_dict(spec.to_dict() | {"name": "case"}, path=tmp_path / "case.toml")
    assert again == spec


@pytest.mark.parametrize(
    "change, message",
    [
        (("seed = 3", 'seed = 3\nsampler = "sobol"'), "key 'sampler' is unknown; allowed keys: name, description"),
        (("noise_seed =", "gravity ="), "[factors]: factor 'gravity' is unknown; allowed factors: terrain_seed"),
        (
            ("[0, 1000]", "[1000, 0]"),
            "[factors] terrain_seed: range = [1000, 0] is reversed or empty; allowed: [lo, hi] with lo < hi",
        ),
        (("[0, 1000]", "[5, 5]"), "is reversed or empty"),
        (("[0, 1000], integer = true", "[0.5, 10.0]"), "terrain_seed = 0.5 is invalid; allowed: an integer"),
        (("levels = [0, 1, 2]", "levels = [0, -1]"), "[factors] noise_seed: noise_seed = -1 is invalid"),
        (("levels = [0, 1, 2]", "levels = [0, 0]"), "levels lists a value twice"),
        (("levels = [0, 1, 2]", "levels = [0], range = [0, 1]"), "needs exactly one of levels"),
        (
            ("levels = [0, 1, 2]", "levels = [0], step = 1"),
            "key 'step' is unknown; allowed keys: levels, range, integer",
        ),
        (("integer = true", "integer = false"), "integer = false is invalid; terrain_seed takes integers only"),
        (('design = "lhs"', 'design = "sobol"'), "design = 'sobol' is invalid; allowed: grid, lhs"),
        (("samples = 10", "samples = 0"), "samples = 0 is invalid; allowed: an integer >= 1"),
        (
            ('modes = ["closed_loop", "open_loop"]', 'modes = ["fast"]'),
            "modes: 'fast' is unknown; allowed: closed_loop",
        ),
        (('soles = ["bed"]', 'soles = ["jelly"]'), "soles: 'jelly' is unknown; allowed: bed, rigid, ffrf"),
        (('scenario = "paper_gravel"', 'scenario = "moon_base"'), "scenario: scenario 'moon_base' is unknown"),
        (('scenario = "paper_gravel"', 'scenario = "paper_flat"'), "[factors] terrain_seed applies to gravel only"),
        (
            ("noise_seed = {{ levels = [0, 1, 2] }}", "stone_max = {{ levels = [0.005, 0.02] }}"),
            "[factors] stone_max: stone_max = 0.005 m is below the scenario's stone_min = 0.01 m",
        ),
        (
            ('scenario = "paper_gravel"', 'scenario = "paper_gravel"\nscenarios = ["paper_flat"]'),
            "give exactly one of scenario",
        ),
        (("seed = 3", 'seed = 3\ncontroller = "stiff"'), "controller 'stiff' is unknown: give one of default, paper"),
        (("seed = 3", 'seed = 3\ncontroller = "missing.toml"'), "controller"),
        (("seed = 3", "seed = 3\ncontroller = 2"), "controller must be a preset name or a .toml file, got 2"),
    ],
)
def test_bad_specs_are_one_line_errors(tmp_path, change, message):
    old, new = change
    assert old in GOOD
    p = _write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(ValueError) as info:
        load_spec(p)
    msg = str(info.value)
    assert msg.startswith(str(p)) and message in msg and "\n" not in msg, msg


def test_controller_preset_and_file(tmp_path):
    """The campaign's controller: the default preset unless named; a configuration file
    relative to the campaign's folder; the shipped paper-preset twins run the same samples."""
    assert load_spec(_write(tmp_path, GOOD)).controller == "default"
    spec = load_spec(_write(tmp_path, GOOD.replace("seed = 3", 'seed = 3\ncontroller = "paper"')))
    assert spec.controller == "paper" and spec.controller_ref() == "paper"
    (tmp_path / "ctl").mkdir()
    (tmp_path / "ctl" / "mine.toml").write_text((CONTROLLERS / "paper.toml").read_text())
    spec = load_spec(_write(tmp_path, GOOD.replace("seed = 3", 'seed = 3\ncontroller = "ctl/mine.toml"')))
    assert spec.controller_ref() == str((tmp_path / "ctl" / "mine.toml").resolve())
    for name in ("gravel_seeds", "ablation"):
        a, b = load_spec(name), load_spec(name + "_paper")
        assert a.controller == "default" and b.controller == "paper"
        assert (a.design, a.samples, a.seed, a.factors, a.scenarios) == (
            b.design,
            b.samples,
            b.seed,
            b.factors,
            b.scenarios,
        )
        assert b.modes == ("closed_loop",)


def test_name_must_match_the_file(tmp_path):
    p = tmp_path / "other.toml"
    p.write_text(GOOD.format(name="case"))
    with pytest.raises(ValueError, match=r"other.toml: name = 'case' must match the file name 'other'"):
        load_spec(p)


def test_grid_needs_levels_and_no_samples(tmp_path):
    text = GOOD.format(name="case").replace('design = "lhs"', 'design = "grid"').replace("samples = 10\nseed = 3\n", "")
    with pytest.raises(ValueError, match="terrain_seed: a grid needs levels"):
        load_spec(_write(tmp_path, text))
    with pytest.raises(ValueError, match='samples and seed are for design = "lhs"'):
        load_spec(_write(tmp_path, GOOD.format(name="case").replace('design = "lhs"', 'design = "grid"')))
    big = text.replace(
        "terrain_seed = { range = [0, 1000], integer = true }",
        "terrain_seed = {{ levels = [{}] }}".format(", ".join(str(i) for i in range(400))),
    )
    big = big.replace(
        "noise_seed = { levels = [0, 1, 2] }",
        "noise_seed = {{ levels = [{}] }}".format(", ".join(str(i) for i in range(400))),
    )
    with pytest.raises(ValueError, match=f"the design has 320000 runs; allowed: at most {MAX_RUNS}"):
        load_spec(_write(tmp_path, big))


def test_rigid_sole_with_sole_stiffness(tmp_path):
    text = (
        GOOD.format(name="case").replace('soles = ["bed"]', 'soles = ["bed", "rigid"]')
        + "sole_stiffness_scale = { range = [0.5, 1.5] }\n"
    )
    with pytest.raises(ValueError, match="sole_stiffness_scale scales a foam sole; soles must not include rigid"):
        load_spec(_write(tmp_path, text))


def test_cli_bad_spec_exits_2_with_one_line(tmp_path, capsys):
    p = _write(tmp_path, GOOD.replace("[0, 1000]", "[1000, 0]"))
    assert cli.main(["campaign", "--spec", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("softsole campaign: error: ") and "reversed" in err and "\n" not in err
    assert cli.main(["campaign", "--spec", "no_such_campaign"]) == 2
    err = capsys.readouterr().err.strip()
    assert "campaign 'no_such_campaign' is unknown; shipped campaigns: ablation" in err
    assert not (tmp_path / "out").exists()


def test_a_folder_or_a_missing_file_is_not_a_campaign(tmp_path):
    (tmp_path / "dir").mkdir()
    with pytest.raises(ValueError, match="is a folder; allowed: a shipped campaign name or a .toml file"):
        load_spec(tmp_path / "dir")
    with pytest.raises(ValueError, match=r"campaign file '.*nope\.toml' does not exist"):
        load_spec(tmp_path / "nope.toml")
