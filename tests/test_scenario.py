"""Scenario files: every shipped one loads; bad values give clear errors."""

from __future__ import annotations

import re

import pytest

from cosim.scenario import (
    MODES,
    SOLE_KINDS,
    list_scenarios,
    load_scenario,
)

REQUIRED = {"paper_flat", "paper_gravel", "gravel_8_steps", "plank_to_gravel"}

GOOD = """
name = "{name}"
[plan]
preset = "paper"
[terrain]
kind = "gravel"
seed = 3
stone_min = 0.010
stone_max = 0.020
[run]
settle_time = 1.5
"""


def _write(tmp_path, text, name="case"):
    p = tmp_path / f"{name}.toml"
    p.write_text(text.format(name=name))
    return p


def test_required_scenarios_are_shipped_and_load():
    names = set(list_scenarios())
    assert REQUIRED <= names
    for name in names:
        sc = load_scenario(name)
        assert sc.name == name
        assert sc.sole in SOLE_KINDS
        assert sc.control_period == pytest.approx(0.005)
        assert sc.fall_height == pytest.approx(0.5)
        assert sc.final_com_tolerance == pytest.approx(0.05)
        assert sc.settle_time >= 0


def test_paper_scenarios_match_the_paper():
    flat, gravel = load_scenario("paper_flat"), load_scenario("paper_gravel")
    assert flat.plan == {"preset": "paper"} and gravel.plan == {"preset": "paper"}
    assert flat.terrain_kind == "flat"
    assert gravel.terrain_kind == "gravel"
    assert gravel.terrain["stone_min"] == pytest.approx(0.010)
    assert gravel.terrain["stone_max"] == pytest.approx(0.020)
    for name in ("gravel_8_steps", "plank_to_gravel"):
        sc = load_scenario(name)
        assert sc.plan["n_steps"] == 8
        assert sc.plan["ssp"] == pytest.approx(1.0) and sc.plan["dsp"] == pytest.approx(2.0)


def test_good_file_loads(tmp_path):
    sc = load_scenario(_write(tmp_path, GOOD))
    assert sc.terrain == {"seed": 3, "stone_min": 0.010, "stone_max": 0.020}
    assert sc.settle_time == 1.5
    assert sc.sole == "bed" and sc.noise_preset == "default"
    assert MODES == ("closed_loop", "open_loop", "rigid")


@pytest.mark.parametrize(
    "old,new,pattern",
    [
        ("settle_time = 1.5", "settle_time = -1.0", r"\[run\] settle_time = -1.0 is invalid; allowed: a number >= 0"),
        ("settle_time = 1.5", "settle_tme = 1.0", r"\[run\] key 'settle_tme' is unknown; allowed keys: .*settle_time"),
        (
            'kind = "gravel"',
            'kind = "lava"',
            r"\[terrain\] kind = 'lava' is invalid; allowed: flat, gravel, plank_to_gravel",
        ),
        ("seed = 3", "seed = -2", r"\[terrain\] seed = -2 is invalid; allowed: an integer >= 0"),
        ("seed = 3", "seed = 1.5", r"\[terrain\] seed = 1.5 is invalid"),
        ("stone_min = 0.010", "stone_min = 0.030", r"stone_min = 0.03 must not exceed stone_max = 0.02"),
        ("stone_min = 0.010", "stone_size = 0.01", r"\[terrain\] key 'stone_size' is unknown"),
        ('preset = "paper"', 'preset = "fast"', r"\[plan\] preset = 'fast' is invalid; allowed: paper"),
        ('preset = "paper"', "n_steps = 4\nssp = -1.0", r"\[plan\] ssp = -1.0 is invalid; allowed: a number > 0"),
        ('preset = "paper"', "n_steps = 0", r"\[plan\] n_steps = 0 is invalid"),
        ('preset = "paper"', 'preset = "paper"\nn_steps = 3', r"takes no other keys"),
        ("[run]", '[sole]\nkind = "ffrf2"\n[run]', r"\[sole\] kind = 'ffrf2' is invalid; allowed: bed, rigid"),
        ("[run]", "[colour]\nred = 1\n[run]", r"top-level key 'colour' is unknown"),
        ("[run]", "[noise]\nimu_std = -0.1\n[run]", r"\[noise\] imu_std = -0.1 is invalid"),
        ("settle_time = 1.5", "max_time = -3", r"\[run\] max_time = -3 is invalid; allowed: a number > 0"),
        ("settle_time = 1.5", "control_period = 0", r"\[run\] control_period = 0 is invalid; allowed: a number > 0"),
        # physical ranges
        (
            'preset = "paper"',
            "n_steps = 4\nssp = 1e-9",
            r"\[plan\] ssp = 1e-09 is invalid; allowed: a number > 0, from 0.2 to 10 s",
        ),
        (
            'preset = "paper"',
            "n_steps = 4\ndsp = 0.01",
            r"\[plan\] dsp = 0.01 is invalid; allowed: a number > 0, from 0.1 to 10 s",
        ),
        (
            'preset = "paper"',
            "n_steps = 100000000",
            r"\[plan\] n_steps = 100000000 is invalid; allowed: an integer >= 1, at most 1000",
        ),
        (
            'preset = "paper"',
            "n_steps = 4\nturn = 6.3",
            r"\[plan\] turn = 6.3 is invalid; allowed: a number, from -0.785 to 0.785 rad",
        ),
        (
            'preset = "paper"',
            "n_steps = 4\nfinal_hold = 1e6",
            r"\[plan\] final_hold = 1000000.0 is invalid; allowed: a number >= 0, at most 60 s",
        ),
        (
            "settle_time = 1.5",
            "control_period = 0.5",
            r"\[run\] control_period = 0.5 is invalid; allowed: a number > 0, from 0.001 to 0.05 s",
        ),
        (
            "settle_time = 1.5",
            "max_time = 1e5",
            r"\[run\] max_time = 100000.0 is invalid; allowed: a number > 0, at most 3600 s",
        ),
        (
            "settle_time = 1.5",
            "fall_height = 3.0",
            r"\[run\] fall_height = 3.0 is invalid; allowed: a number > 0, at most 1.5 m",
        ),
        (
            "seed = 3",
            "seed = 3\npacking = 0.95",
            r"\[terrain\] packing = 0.95 is invalid; allowed: a number > 0, from 0.05 to 0.8",
        ),
        (
            "seed = 3",
            "seed = 3\nx_min = -50.0",
            r"\[terrain\] x_min = -50.0 is invalid; allowed: a number, from -5 to 5 m",
        ),
        (
            "seed = 3",
            "seed = 3\nx_min = -4.0\nx_max = 4.0",
            r"\[terrain\] covers \(x_max - x_min\) \* \(y_max - y_min\) = 4.8 m²; allowed: at most 1.5 m²",
        ),
        (
            "seed = 3",
            "seed = 3\nx_min = -5.0\nx_max = 5.0\ny_min = -0.07\ny_max = 0.07",
            r"\[terrain\] 10 m x 0.14 m needs 9716681 height samples on the 0.5 mm grid with its margins; "
            r"allowed: at most 8e\+06",
        ),
        (
            "[run]",
            "[noise]\nft_force_std = 1e4\n[run]",
            r"\[noise\] ft_force_std = 10000.0 is invalid; allowed: a number >= 0, at most 100 N",
        ),
        (
            "[run]",
            "[noise]\nft_force_bias = [0.0, 0.0, 1e4]\n[run]",
            r"\[noise\] ft_force_bias = .* allowed: 3 numbers of at most 200 N each",
        ),
        (
            "[run]",
            "[servo]\ndamping_ratio = 1e3\n[run]",
            r"\[servo\] damping_ratio = 1000.0 is invalid; allowed: a number >= 0, at most 10",
        ),
    ],
)
def test_bad_values_give_clear_errors(tmp_path, old, new, pattern):
    assert old in GOOD
    path = _write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(ValueError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert str(path) in msg, msg
    assert re.search(pattern, msg), msg


def test_name_must_match_file_and_unknown_name(tmp_path):
    p = tmp_path / "other.toml"
    p.write_text(GOOD.format(name="case"))
    with pytest.raises(ValueError, match="must match the file name 'other'"):
        load_scenario(p)
    with pytest.raises(ValueError, match="scenario 'no_such' is unknown; shipped scenarios: .*paper_flat"):
        load_scenario("no_such")
    bad = tmp_path / "broken.toml"
    bad.write_text("name = \n")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_scenario(bad)


def test_with_overrides_checks_sole():
    sc = load_scenario("paper_flat")
    assert sc.with_overrides(sole="rigid").sole == "rigid"
    with pytest.raises(ValueError, match="allowed: bed, rigid"):
        sc.with_overrides(sole="jelly")


def test_shipped_terrains_build_as_specified():
    import numpy as np

    for name in list_scenarios():
        sc = load_scenario(name)
        ground = sc.build_terrain()
        if sc.terrain_kind == "flat":
            assert float(ground.height(0.3, -0.2)) == sc.terrain.get("z", 0.0)
            continue
        gravel = ground.gravel if sc.terrain_kind == "plank_to_gravel" else ground
        d = gravel.diameters
        assert d.min() >= sc.terrain["stone_min"] - 1e-12 and d.max() <= sc.terrain["stone_max"] + 1e-12
        # The whole walk (feet start at x = 0, 0.224 m long) lies on the terrain's extent.
        assert ground.extent[0] <= -0.15 and ground.extent[1] >= 0.40
        if sc.terrain_kind == "plank_to_gravel":
            x_end = sc.terrain["x_min"] + sc.terrain["plank_length"]
            assert ground.x_end == pytest.approx(x_end)
            assert np.all(ground.height(np.linspace(-0.3, x_end - 1e-3, 20), 0.0) == sc.terrain["plank_height"])


def test_terrain_errors_name_the_file(tmp_path):
    text = GOOD.replace('kind = "gravel"', 'kind = "plank_to_gravel"\nplank_length = 0.5\nx_min = -0.3\nx_max = 0.1')
    sc = load_scenario(_write(tmp_path, text))
    with pytest.raises(ValueError, match=r"case.toml: \[terrain\] x_max = 0.1 m leaves no gravel after the plank"):
        sc.build_terrain()


def test_shipped_plans_build():
    for name in list_scenarios():
        plan = load_scenario(name).build_plan()
        assert plan.ssp == pytest.approx(1.0) and plan.dsp == pytest.approx(2.0)
        if name.startswith("paper_"):
            assert [round(s.x, 4) for s in plan.steps] == [0.0667, 0.1333, 0.2, 0.2]
            assert [s.side for s in plan.steps] == ["right", "left", "right", "left"]
        else:
            assert len(plan.steps) == 8
            assert plan.final_com()[0] == pytest.approx(7 * 0.0667)


def test_plan_errors_name_the_file(tmp_path):
    text = GOOD.replace('preset = "paper"', "n_steps = 3\nstep_length = 0.5")
    sc = load_scenario(_write(tmp_path, text))
    with pytest.raises(ValueError, match=r"case.toml: \[plan\] .*0.35"):
        sc.build_plan()


def test_noise_options(tmp_path):
    text = GOOD.replace("[run]", '[noise]\npreset = "none"\nft_force_std = 0.3\nft_force_bias = [0.0, 0.0, 2.0]\n[run]')
    noise = load_scenario(_write(tmp_path, text)).build_noise()
    assert noise.ft_force_std == 0.3 and noise.ft_force_bias == (0.0, 0.0, 2.0)
    assert noise.encoder_std == 0.0  # the "none" preset
    assert load_scenario("paper_flat").build_noise().ft_force_std > 0  # default: realistic noise
    text = GOOD.replace("[run]", "[noise]\nft_colour_std = 0.3\n[run]")
    with pytest.raises(ValueError, match=r"case.toml: \[noise\] unknown noise option\(s\) \['ft_colour_std'\]"):
        load_scenario(_write(tmp_path, text)).build_noise()
    text = GOOD.replace("[run]", "[noise]\nft_force_bias = [1.0, 2.0]\n[run]")
    with pytest.raises(ValueError, match=r"\[noise\] ft_force_bias = \[1.0, 2.0\] is invalid"):
        load_scenario(_write(tmp_path, text))


def test_servo_options(tmp_path):
    sc = load_scenario("paper_flat")
    gains = sc.build_servo_gains()
    assert gains.velocity_feedforward is False and gains.torque_limits is True
    text = GOOD.replace("[run]", "[servo]\nvelocity_feedforward = 1\n[run]")
    with pytest.raises(ValueError, match=r"\[servo\] velocity_feedforward = 1 is invalid; allowed: true or false"):
        load_scenario(_write(tmp_path, text))
    text = GOOD.replace("[run]", "[servo]\nkp = 3.0\n[run]")
    with pytest.raises(ValueError, match=r"\[servo\] key 'kp' is unknown; allowed keys: damping_ratio"):
        load_scenario(_write(tmp_path, text))
    text = GOOD.replace("[run]", "[servo]\nfull_torque_error = 0.0\n[run]")
    with pytest.raises(ValueError, match=r"full_torque_error = 0.0 is invalid; allowed: a number > 0"):
        load_scenario(_write(tmp_path, text))


def test_a_negative_step_length_walks_backwards(tmp_path):
    text = GOOD.replace('preset = "paper"', "n_steps = 4\nstep_length = -0.05")
    plan = load_scenario(_write(tmp_path, text)).build_plan()
    xs = [s.x for s in plan.steps]
    assert xs == sorted(xs, reverse=True) and xs[-1] == pytest.approx(-0.15)
    import cosim.scenario as scenario  # and the schema says so

    assert "a negative" in scenario.__doc__ and "walks backwards" in scenario.__doc__


def test_run_timing_needs_the_controller_tick_and_whole_simulator_steps(tmp_path):
    from cosim.scenario import check_run_timing

    sc = load_scenario("paper_flat")
    assert check_run_timing(sc, 0.005, 0.001, 16.0) == 3600  # 16 s plan + 2 s settling at 5 ms
    with pytest.raises(
        ValueError,
        match=r"control_period = 0.005 s differs from the controller's tick "
        r"controller.dt = 0.004 s",
    ):
        check_run_timing(sc, 0.004, 0.001, 16.0)
    with pytest.raises(
        ValueError,
        match=r"control_period = 0.005 s is not a multiple of the simulator's "
        r"step 0.002 s",
    ):
        check_run_timing(sc, 0.005, 0.002, 16.0)
    with pytest.raises(ValueError, match=r"the walk lasts 4002 s .*at most 3600 s"):
        check_run_timing(sc, 0.005, 0.001, 4000.0)


def test_digest_depends_on_contents_not_on_the_file(tmp_path):
    (tmp_path / "x").mkdir()
    a = load_scenario(_write(tmp_path, GOOD, name="a"))
    b = load_scenario(_write(tmp_path / "x", GOOD, name="a"))
    c = load_scenario(_write(tmp_path / "x", GOOD.replace("seed = 3", "seed = 4"), name="a"))
    assert a.digest() == b.digest() and a.path != b.path
    assert a.digest() != c.digest()


def test_a_folder_or_a_binary_file_is_not_a_scenario(tmp_path):
    (tmp_path / "dir").mkdir()
    with pytest.raises(ValueError, match="is a folder; allowed: a shipped scenario name or a .toml file"):
        load_scenario(tmp_path / "dir")
    (tmp_path / "junk.toml").write_bytes(bytes(range(128, 256)))
    with pytest.raises(ValueError, match=r"junk.toml: cannot be read as a TOML text file"):
        load_scenario(tmp_path / "junk.toml")


def test_terrain_seed_override_changes_the_stones_and_nothing_else():
    import dataclasses

    import numpy as np

    sc = load_scenario("paper_gravel")
    other = sc.with_terrain_seed(7)
    assert sc.terrain_seed == 0 and other.terrain_seed == 7
    assert other.terrain == {**sc.terrain, "seed": 7}
    for f in dataclasses.fields(sc):
        if f.name != "terrain":
            assert getattr(other, f.name) == getattr(sc, f.name), f.name
    a, b = sc.build_terrain(), other.build_terrain()
    assert a.extent == b.extent
    x, y = np.meshgrid(np.linspace(-0.3, 0.5, 161), np.linspace(-0.25, 0.25, 101))
    ha, hb = a.height(x, y), b.height(x, y)
    assert np.abs(ha - hb).max() > 5e-3  # other stones
    z = sc.terrain.get("z", 0.0)
    assert ha.max() <= z + 1e-12 and hb.max() <= z + 1e-12  # the same top plane
    for d in (a.diameters, b.diameters):
        assert d.min() >= sc.terrain["stone_min"] - 1e-12 and d.max() <= sc.terrain["stone_max"] + 1e-12
    assert sc.with_terrain_seed(0) == sc
    with pytest.raises(ValueError, match="a terrain seed needs a gravel terrain; .*paper_flat.toml is flat"):
        load_scenario("paper_flat").with_terrain_seed(1)
    with pytest.raises(ValueError, match="terrain seed -1 is invalid; allowed: an integer >= 0"):
        sc.with_terrain_seed(-1)
