"""`softsole walk/ablation/demo`: registered, parse their options, clear errors."""
from __future__ import annotations

import pytest

from cosim import cli


def test_commands_are_registered():
    parser = cli.build_parser()
    args = parser.parse_args(["walk", "--scenario", "paper_flat", "--mode", "open_loop", "--sole", "rigid",
                              "--seed", "3", "--out", "x", "--json"])
    assert (args.scenario, args.mode, args.sole, args.seed, args.out, args.json) == (
        "paper_flat", "open_loop", "rigid", 3, "x", True)
    args = parser.parse_args(["ablation", "--scenarios", "paper_flat", "--modes", "rigid"])
    assert args.scenarios == ["paper_flat"] and args.modes == ["rigid"] and args.soles == ["bed"]
    assert args.out == "out/ablation"
    args = parser.parse_args(["demo"])
    assert args.out == "out" and args.seed == 0


@pytest.mark.parametrize("argv", [
    ["walk", "--scenario", "paper_flat", "--mode", "fast"],
    ["walk", "--scenario", "paper_flat", "--sole", "jelly"],
    ["walk", "--scenario", "paper_flat", "--seed", "-1"],
    ["walk"],
])
def test_bad_options_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "usage: softsole walk" in err


def test_unknown_scenario_is_a_one_line_error(capsys, tmp_path):
    assert cli.main(["walk", "--scenario", "moon_base", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("softsole walk: error: scenario 'moon_base' is unknown; shipped scenarios:")
    assert "\n" not in err
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[plan]\npreset = "paper"\n[terrain]\nkind = "flat"\n[run]\nsettle_time = -2\n')
    assert cli.main(["walk", "--scenario", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml: [run] settle_time = -2 is invalid; allowed: a number >= 0" in err


def test_sole_stiffness_lines():
    import numpy as np

    from cosim.walk_cli import sole_stiffness_lines
    from sole_fem.model import SoleModel

    sole = SoleModel.default()
    text = "\n".join(sole_stiffness_lines(sole))
    assert f"F_z0 = {sole.fz0:.1f} N" in text
    assert f"k_z  = {np.asarray(sole.K6)[2, 2]:.4g} N/m" in text
    assert "J(μ0)" in text and "δ0" in text


def test_walk_json_prints_one_object(tmp_path, capsys):
    import json

    src = (cli_dir() / "paper_flat.toml").read_text()
    short = tmp_path / "short_flat.toml"
    short.write_text(src.replace('name = "paper_flat"', 'name = "short_flat"')
                     .replace("settle_time = 2.0", "settle_time = 2.0\nmax_time = 0.1"))
    out = tmp_path / "out"
    code = cli.main(["walk", "--scenario", str(short), "--out", str(out), "--json", "--no-progress",
                     "--no-plots"])
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # stdout is exactly one JSON object
    assert code == 1 and data["success"] is False and data["plan_completed"] is False
    assert data["sim_time_s"] == 0.1 and data["n_ticks"] == 20
    for key in ("success", "fell", "com_rms_error_m", "zmp_rms_error_m", "max_zmp_outside_support_m",
                "sim_time_s", "wall_time_s", "rtf"):
        assert key in data
    assert json.loads((out / "summary.json").read_text())["n_ticks"] == 20
    assert (out / "log.npz").exists() and (out / "log.csv").exists()


def cli_dir():
    from cosim.scenario import SCENARIO_DIR

    return SCENARIO_DIR


def test_walk_terrain_seed_is_the_scenario_file_with_that_seed(tmp_path, capsys):
    """``--terrain-seed 7`` walks exactly what the scenario file with ``seed = 7`` walks
    (same log, bit for bit), and the summary records both seeds."""
    import json

    import numpy as np

    src = (cli_dir() / "paper_gravel.toml").read_text().replace("settle_time = 2.0", "settle_time = 2.0\nmax_time = 0.1")
    assert "seed = 0 " in src
    base = tmp_path / "short_gravel.toml"
    base.write_text(src.replace('name = "paper_gravel"', 'name = "short_gravel"'))
    edited = tmp_path / "edit" / "short_gravel.toml"
    edited.parent.mkdir()
    edited.write_text(base.read_text().replace("seed = 0 ", "seed = 7 "))
    common = ["--json", "--no-progress", "--no-plots", "--seed", "3"]
    cli.main(["walk", "--scenario", str(base), "--terrain-seed", "7", "--out", str(tmp_path / "a"), *common])
    a = json.loads(capsys.readouterr().out)
    cli.main(["walk", "--scenario", str(edited), "--out", str(tmp_path / "b"), *common])
    b = json.loads(capsys.readouterr().out)
    assert (a["terrain_seed"], a["noise_seed"], a["seed"]) == (7, 3, 3) and b["terrain_seed"] == 7
    la, lb = np.load(tmp_path / "a" / "log.npz"), np.load(tmp_path / "b" / "log.npz")
    assert sorted(la.files) == sorted(lb.files)
    for k in la.files:
        if not k.endswith("_us"):  # the controller's own timings (wall clock)
            np.testing.assert_array_equal(la[k], lb[k], err_msg=k)
    assert cli.main(["walk", "--scenario", "paper_flat", "--terrain-seed", "1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("softsole walk: error: a terrain seed needs a gravel terrain") and "\n" not in err


def test_walk_set_options_are_checked(tmp_path, capsys):
    for argv, msg in ((["--set", "payload=-1"], "payload = -1.0 is invalid; allowed: a number in [0, 20] kg"),
                      (["--set", "mass=1"], "factor 'mass' is unknown; allowed factors: terrain_seed"),
                      (["--set", "payload"], "--set 'payload' is invalid; allowed: NAME=VALUE"),
                      (["--set", "noise_seed=2"], "--set noise_seed: give the seed with --seed"),
                      (["--set", "payload=1", "--set", "payload=2"], "--set payload is given twice")):
        assert cli.main(["walk", "--scenario", "paper_flat", "--out", str(tmp_path), *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert msg in err and "\n" not in err, err
