"""``softsole bench``: runs through the CLI, prints the documented JSON, rejects bad input."""

import json

from cosim.cli import main


def test_bench_json_has_step_and_block_figures(capsys):
    assert main(["bench", "--json", "--ticks", "40"]) == 0
    r = json.loads(capsys.readouterr().out)
    step = r["controller_step_us"]
    assert 0 < step["median"] <= step["p99"] <= step["max"]
    assert set(r["blocks_us"]) == {"safety", "observer_wpg", "zmp_com", "distribution", "admittance", "wbc", "log"}
    blocks = sum(v["median"] for v in r["blocks_us"].values())
    # the blocks account for the step (medians of parts vs median of the whole: loose)
    assert 0.3 * step["median"] < blocks < 3.0 * step["median"]
    assert r["ticks"] == 40 and r["mode"] == "closed_loop" and r["controller"] == "default"
    assert "kinematic" in r["plant"]
    # the paper's plan never drives a joint to its box: the Cholesky step every tick
    assert r["qp_box_active_ticks"] == 0 and r["qp_iterations"]["max"] == 0


def test_bench_paper_controller(capsys):
    assert main(["bench", "--json", "--ticks", "20", "--controller", "paper"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["controller"] == "paper" and r["ticks"] == 20


def test_bench_text_report(capsys):
    assert main(["bench", "--ticks", "10", "--mode", "rigid"]) == 0
    out = capsys.readouterr().out
    assert "median" in out and "p99" in out and "wbc" in out


def test_bench_unknown_controller_is_a_one_line_error(capsys):
    assert main(["bench", "--ticks", "5", "--controller", "nosuch"]) == 2
    err = capsys.readouterr().err
    assert "controller 'nosuch' is unknown" in err and "Traceback" not in err


def test_bench_bad_ticks_is_a_one_line_error(capsys):
    assert main(["bench", "--ticks", "-3"]) == 2
    err = capsys.readouterr().err
    assert "--ticks must be an integer >= 0" in err and "Traceback" not in err


def test_bench_replay_reproduces_the_commands(capsys):
    assert main(["bench", "--json", "--ticks", "60", "--replay"]) == 0
    r = json.loads(capsys.readouterr().out)
    rep = r["replay_step_us"]
    assert 0 < rep["median"] <= rep["p99"] <= rep["max"]
    # a fresh controller fed the same readings gives the same commands (deterministic)
    assert r["replay_max_command_diff"] == 0.0
