"""`softsole walk/ablation/demo`: registered, parse their options, clear errors."""

from __future__ import annotations

import pytest

from cosim import cli


def test_commands_are_registered():
    parser = cli.build_parser()
    args = parser.parse_args(
        [
            "walk",
            "--scenario",
            "paper_flat",
            "--mode",
            "open_loop",
            "--sole",
            "rigid",
            "--seed",
            "3",
            "--out",
            "x",
            "--json",
        ]
    )
    assert (args.scenario, args.mode, args.sole, args.seed, args.out, args.json) == (
        "paper_flat",
        "open_loop",
        "rigid",
        3,
        "x",
        True,
    )
    args = parser.parse_args(["ablation", "--scenarios", "paper_flat", "--modes", "rigid"])
    assert args.scenarios == ["paper_flat"] and args.modes == ["rigid"] and args.soles == ["bed"]
    assert args.out == "out/ablation"
    args = parser.parse_args(["demo"])
    assert args.out == "out" and args.seed == 0


@pytest.mark.parametrize(
    "argv",
    [
        ["walk", "--scenario", "paper_flat", "--mode", "fast"],
        ["walk", "--scenario", "paper_flat", "--sole", "jelly"],
        ["walk", "--scenario", "paper_flat", "--seed", "-1"],
        ["walk"],
    ],
)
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


def test_walk_json_prints_one_object(tmp_path, capsys, summary_keys):
    import json

    src = (cli_dir() / "paper_flat.toml").read_text()
    short = tmp_path / "short_flat.toml"
    short.write_text(
        src.replace('name = "paper_flat"', 'name = "short_flat"').replace(
            "settle_time = 2.0", "settle_time = 2.0\nmax_time = 0.1"
        )
    )
    out = tmp_path / "out"
    code = cli.main(["walk", "--scenario", str(short), "--out", str(out), "--json", "--no-progress", "--no-plots"])
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # stdout is exactly one JSON object
    assert code == 1 and data["success"] is False and data["plan_completed"] is False
    assert data["sim_time_s"] == 0.1 and data["n_ticks"] == 20
    for key in summary_keys:
        assert key in data
    assert json.loads((out / "summary.json").read_text())["n_ticks"] == 20
    assert (out / "log.npz").exists() and (out / "log.csv").exists()


def cli_dir():
    from cosim.scenario import SCENARIO_DIR

    return SCENARIO_DIR


# ------------------------------------------- bad input: exit 2 before any physics step
STEPS = "n_steps = 4\nstep_length = 0.05\nssp = 1.0\ndsp = 2.0"


def _scenario(tmp_path, replace=(), name="case"):
    text = (cli_dir() / "paper_flat.toml").read_text().replace('name = "paper_flat"', f'name = "{name}"')
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new, 1)
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    return p


@pytest.fixture
def no_physics(monkeypatch):
    """Fails the test (and the command, exit 3) if a Simulation is ever built."""
    from cosim import simulation

    built = []

    def refuse(self, *a, **k):
        built.append(True)
        raise AssertionError("a Simulation was built: physics would have run")

    monkeypatch.setattr(simulation.Simulation, "__init__", refuse)
    return built


@pytest.mark.parametrize(
    "replace, pattern",
    [
        (
            [('preset = "paper"', STEPS.replace("ssp = 1.0", "ssp = 1e-9"))],
            r"\[plan\] ssp = 1e-09 is invalid; allowed: a number > 0, from 0.2 to 10 s",
        ),
        (
            [('preset = "paper"', STEPS.replace("n_steps = 4", "n_steps = 100000000"))],
            r"\[plan\] n_steps = 100000000 is invalid; allowed: an integer >= 1, at most 1000",
        ),
        (
            [('preset = "paper"', STEPS.replace("n_steps = 4", "n_steps = 1000").replace("ssp = 1.0", "ssp = 5.0"))],
            r"the walk lasts 7\d\d\d s .*allowed: at most 3600 s of simulated time",
        ),
        (
            [('preset = "paper"', STEPS.replace("step_length = 0.05", "step_length = 0.5"))],
            r"\[plan\] .*beyond the leg reach",
        ),
        (
            [("control_period = 0.005", "control_period = 0.5")],
            r"\[run\] control_period = 0.5 is invalid; allowed: a number > 0, from 0.001 to 0.05 s",
        ),
        (
            [("control_period = 0.005", "control_period = 0.0025")],
            r"\[run\] control_period = 0.0025 s differs from the controller's tick controller.dt = 0.005 s",
        ),
        (
            [("fall_height = 0.5", "fall_height = 0.95")],
            r"\[run\] fall_height = 0.95 m is not below the pelvis height in half-sitting \(0.8\d\d m\)",
        ),
        ([('model = "default"', 'model = "."')], r"\[sole\] model = '.' is a folder"),
        ([('model = "default"', 'model = "broken.json"')], r"\[sole\] model: sole model file .*broken.json"),
        ([('kind = "flat"', 'kind = "gravel"\nx_min = -5.0\nx_max = 5.0')], r"\[terrain\] covers .* = 6 m²"),
    ],
)
def test_bad_scenario_values_exit_2_before_any_physics(tmp_path, capsys, no_physics, replace, pattern):
    (tmp_path / "broken.json").write_text('{"length": 0.2, "width": 0.1}')
    sc = _scenario(tmp_path, replace)
    out = tmp_path / "out"
    assert cli.main(["walk", "--scenario", str(sc), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("softsole walk: error: "), err
    assert str(sc) in err
    import re

    assert re.search(pattern, err), err
    assert not no_physics
    assert not (out / "run.json").exists()  # refused before the run folder was opened


def test_bad_output_folders_exit_2_before_any_physics(tmp_path, capsys, no_physics):
    (tmp_path / "file").write_text("x")
    for out, word in (
        ("", "--out is empty"),
        (tmp_path / "file", "is an existing file"),
        (tmp_path / "file" / "sub", "cannot be created or written (Not a directory)"),
    ):
        for command in (
            ["walk", "--scenario", "paper_flat"],
            ["demo"],
            ["ablation", "--modes", "rigid"],
            ["compare-soles"],
        ):
            assert cli.main([*command, "--out", str(out), "--no-progress"]) == 2, command
            err = capsys.readouterr().err.strip()
            assert len(err.splitlines()) == 1 and word in err, (command, err)
    assert not no_physics


def test_a_walk_that_would_not_fit_in_memory_is_refused(tmp_path, capsys, no_physics, monkeypatch):
    import sole_fem.resources as res

    monkeypatch.setattr(res, "available_memory", lambda: 50 * 2**20)
    assert cli.main(["walk", "--scenario", "paper_flat", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    # 18 s of walk and settling, plus what the online pattern may add for late landings
    # (4 footsteps x wpg.max_wait 0.6 s + 1 s): 4280 ticks of 40 kB
    assert "a walk of 4280 ticks needs about 163 MB of memory and 50 MB is free" in err, err
    assert not no_physics


# --------------------------------------------------- exit codes: fall, solver failure
def test_a_fall_exits_1(tmp_path, capsys):
    import json

    sc = _scenario(
        tmp_path,
        [
            (
                'kind = "flat"',
                'kind = "gravel"\nx_min = -0.35\nx_max = 0.55\n'
                "y_min = -0.30\ny_max = 0.30\nstone_min = 0.010\nstone_max = 0.020",
            ),
            ("settle_time = 2.0", "settle_time = 2.0\nmax_time = 7.0"),
        ],
        name="gravel_fall",
    )
    out = tmp_path / "out"
    code = cli.main(
        ["walk", "--scenario", str(sc), "--mode", "rigid", "--out", str(out), "--no-progress", "--no-plots", "--json"]
    )
    data = json.loads(capsys.readouterr().out)
    assert code == 1
    assert data["fell"] is True and data["success"] is False and data["status"] == "complete"
    assert data["sim_time_s"] < 7.0  # stopped by the fall, not by max_time


def test_a_solver_failure_exits_3_with_one_line_and_keeps_the_log(tmp_path, capsys, monkeypatch):
    import json

    from cosim import simulation
    from cosim.logs import read_npz
    from sole_fem.errors import SolverError

    real = simulation.Simulation.advance
    calls = []

    def failing(self, q_cmd, duration=0.005):
        calls.append(1)
        if len(calls) > 10:
            raise SolverError("Newton did not converge (forced by the test)")
        return real(self, q_cmd, duration)

    monkeypatch.setattr(simulation.Simulation, "advance", failing)
    out = tmp_path / "out"
    argv = ["walk", "--scenario", "paper_flat", "--out", str(out), "--no-progress", "--no-plots"]
    assert cli.main(argv) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"softsole walk: solver failed: SolverError: Newton did not converge (forced by the test) "
        f"(the log up to t = 0.055 s is in {out}/) (--debug for the traceback)"
    ]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "error" and "forced by the test" in summary["error"]
    assert json.loads((out / "run.json").read_text())["status"] == "error"
    assert len(read_npz(out / "log.npz")["truth.t"]) == summary["n_ticks"] == 11
    calls.clear()
    assert cli.main(argv + ["--overwrite", "--debug"]) == 3
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "in failing" in err


def test_an_interrupted_ablation_is_marked_and_overwrite_replaces_its_walks(tmp_path, capsys, monkeypatch):
    import json
    import os
    import signal

    from cosim import simulation
    from cosim.run_folder import read_manifest

    sc = _scenario(tmp_path, [("settle_time = 2.0", "settle_time = 2.0\nmax_time = 0.05")], name="tiny")
    out = tmp_path / "abl"
    argv = [
        "ablation",
        "--scenarios",
        str(sc),
        "--modes",
        "rigid",
        "closed_loop",
        "--out",
        str(out),
        "--controllers",
        "default",
        "--no-progress",
        "--no-plots",
    ]
    real = simulation.Simulation.advance
    calls = []

    def advance(self, q_cmd, duration=0.005):  # Ctrl-C during the first walk's 5th tick
        calls.append(1)
        if len(calls) == 5:
            os.kill(os.getpid(), signal.SIGINT)
        return real(self, q_cmd, duration)

    monkeypatch.setattr(simulation.Simulation, "advance", advance)
    assert cli.main(argv) == 130
    assert "interrupted after 1 run(s)" in capsys.readouterr().err
    m = read_manifest(out)
    assert m["kind"] == "ablation" and m["status"] == "interrupted" and m["children"] == ["tiny-rigid-bed-default"]
    assert read_manifest(out / "tiny-rigid-bed-default")["status"] == "interrupted"
    assert not (out / "tiny-closed_loop-bed-default").exists()  # the ablation stopped there
    assert cli.main(argv) == 2  # holds a run
    assert cli.main(argv + ["--overwrite"]) == 0  # no signal this time (calls > 5): both walks
    m = read_manifest(out)
    assert m["status"] == "complete" and m["children"] == ["tiny-rigid-bed-default", "tiny-closed_loop-bed-default"]
    assert {r["mode"] for r in json.loads((out / "ablation.json").read_text())["rows"]} == {"rigid", "closed_loop"}
    assert read_manifest(out / "tiny-rigid-bed-default")["status"] == "complete"


def test_walk_terrain_seed_is_the_scenario_file_with_that_seed(tmp_path, capsys):
    """``--terrain-seed 7`` walks exactly what the scenario file with ``seed = 7`` walks
    (same log, bit for bit), and the summary records both seeds."""
    import json

    import numpy as np

    src = (
        (cli_dir() / "paper_gravel.toml").read_text().replace("settle_time = 2.0", "settle_time = 2.0\nmax_time = 0.1")
    )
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
    for argv, msg in (
        (["--set", "payload=-1"], "payload = -1.0 is invalid; allowed: a number in [0, 20] kg"),
        (["--set", "mass=1"], "factor 'mass' is unknown; allowed factors: terrain_seed"),
        (["--set", "payload"], "--set 'payload' is invalid; allowed: NAME=VALUE"),
        (["--set", "noise_seed=2"], "--set noise_seed: give the seed with --seed"),
        (["--set", "payload=1", "--set", "payload=2"], "--set payload is given twice"),
    ):
        assert cli.main(["walk", "--scenario", "paper_flat", "--out", str(tmp_path), *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert msg in err and "\n" not in err, err


@pytest.mark.parametrize(
    "text, pattern",
    [
        ("[admittance]\nlambda_a = -1e12\n", r"admittance.lambda_a must be in \(-400, 0\) 1/s"),
        ("[zmp_com]\npoles = [-4.0, -4.0, -500.0]\n", r"zmp_com.poles .* unstable"),
        ("[admittance]\nleak_time_constant = -0.2\n", r"leak_time_constant must be a positive number"),
    ],
)
def test_a_bad_controller_file_exits_2_naming_it_before_any_physics(tmp_path, capsys, no_physics, text, pattern):
    import re

    bad = tmp_path / "BAD.toml"
    bad.write_text(text)
    out = tmp_path / "out"
    argv = ["walk", "--scenario", "paper_flat", "--controller", str(bad), "--out", str(out), "--no-progress"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("softsole walk: error: "), err
    assert f"controller configuration {bad}: " in err and re.search(pattern, err), err
    assert not no_physics
    assert not out.exists()
