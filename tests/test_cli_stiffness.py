import json

import numpy as np
import pytest

from cosim.cli import main
from sole_fem.model import SoleModel

FAST = ["--mesh", "8", "5", "2", "--jacobian", "linear_chain_rule"]


def test_json_output_has_the_documented_keys(capsys):
    assert main(["stiffness", "--json", *FAST]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("K6", "J", "delta0", "mesh", "wall_time_s"):
        assert key in data
    K6, J = np.array(data["K6"]), np.array(data["J"])
    assert K6.shape == J.shape == (6, 6)
    assert data["mesh"] == {"nodes": 9 * 6 * 3, "elements": 8 * 5 * 2, "divisions": [8, 5, 2]}
    assert np.all(np.linalg.eigvalsh(K6) > 0)
    fz0 = 39.0 * 9.81 / 2
    np.testing.assert_allclose(J[3], K6[4] / fz0)
    # δ0 = K6⁻¹ · (−w0): the nominal compression
    np.testing.assert_allclose(np.array(data["delta0"])[2], -np.linalg.solve(K6, [0, 0, fz0, 0, 0, 0])[2])
    assert data["wall_time_s"] > 0


def test_parameters_change_the_answer_as_physics_says(capsys):
    main(["stiffness", "--json", *FAST])
    base = np.array(json.loads(capsys.readouterr().out)["K6"])
    main(["stiffness", "--json", *FAST, "--young", "0.64e6"])
    doubled = np.array(json.loads(capsys.readouterr().out)["K6"])
    np.testing.assert_allclose(doubled, 2 * base, rtol=1e-12, atol=1e-9)  # linear in E
    main(["stiffness", "--json", *FAST, "--mass", "78"])
    heavy = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(heavy["K6"], base, rtol=1e-12, atol=1e-9)
    assert heavy["delta0"][2] == pytest.approx(2 * -np.linalg.solve(base, [0, 0, 191.295, 0, 0, 0])[2])


def test_text_output_and_out_file(tmp_path, capsys):
    out = tmp_path / "sole.json"
    assert main(["stiffness", *FAST, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "centre of the sole's top face" in text and "wall time" in text and "K6" in text
    s = SoleModel.from_json(out)
    assert s.fz0 == pytest.approx(39 * 9.81 / 2)


def test_default_jacobian_method_runs_on_a_coarse_mesh(capsys):
    assert main(["stiffness", "--json", "--mesh", "8", "5", "2"]) == 0
    data = json.loads(capsys.readouterr().out)
    J = np.array(data["J"])
    assert J[2, 2] < 0 and J[3, 4] > 0 and J[4, 3] < 0


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--young", "-1"], "Young"),
        (["--poisson", "0.5"], "Poisson"),
        (["--size", "0.2", "0.1", "0"], "size H"),
        (["--size", "0.2", "0.1", "0.3"], "thickness"),
        (["--mass", "0"], "mass"),
        (["--mesh", "3", "2.5", "1"], "integer"),
        (["--mesh", "0", "2", "1"], "integer"),
        (["--young", "nan"], "finite"),
    ],
)
def test_bad_values_give_one_line_error_and_status_2(argv, word, capsys):
    assert main(["stiffness", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("softsole stiffness: error:")
    assert word in err


def test_json_states_units_and_echoes_the_inputs(capsys):
    argv = [
        "stiffness",
        "--json",
        "--mesh",
        "8",
        "5",
        "2",
        "--jacobian",
        "linear_chain_rule",
        "--young",
        "4e5",
        "--poisson",
        "0.3",
        "--size",
        "0.2",
        "0.1",
        "0.02",
        "--mass",
        "50",
    ]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["inputs"] == {
        "young": 4e5,
        "poisson": 0.3,
        "size": [0.2, 0.1, 0.02],
        "mass": 50.0,
        "mesh": [8, 5, 2],
        "jacobian_method": "linear_chain_rule",
    }
    for key in ("K6", "J", "delta0", "fz0", "young", "size", "mass"):
        assert key in data["units"]
    assert "N/m" in data["units"]["K6"] and "N·m/rad" in data["units"]["K6"]
    assert data["fz0"] == pytest.approx(50 * 9.81 / 2)


@pytest.mark.parametrize(
    "mesh, word",
    [(["1", "1", "1"], "--mesh NX must be an integer >= 2"), (["3", "1", "2"], "--mesh NY must be an integer >= 2")],
)
def test_meshes_the_contact_solve_cannot_use_are_refused(mesh, word, capsys):
    assert main(["stiffness", "--mesh", *mesh]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and word in err and "3 x 3 bottom nodes" in err


def _no_fem(monkeypatch):
    from sole_fem import stiffness

    calls = []
    monkeypatch.setattr(stiffness, "compute_stiffness", lambda *a, **k: calls.append(1))
    return calls


def test_a_mesh_that_would_not_fit_in_memory_is_refused_before_any_work(monkeypatch, capsys):
    import sole_fem.resources as res

    calls = _no_fem(monkeypatch)
    monkeypatch.setattr(res, "available_memory", lambda: 2 * 2**30)
    assert main(["stiffness", "--mesh", "60", "36", "10"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(
        "softsole stiffness: error: --mesh 60 36 10 (74481 unknowns) needs about 2.44 GB "
        "of memory and 2 GB is free; allowed: at most 1.6 GB"
    ), err
    assert not calls


def test_out_is_checked_before_any_work(tmp_path, monkeypatch, capsys):
    calls = _no_fem(monkeypatch)
    (tmp_path / "f").write_text("x")
    for out, word in ((tmp_path, "is a folder"), ("", "--out is empty"), (tmp_path / "f" / "s.json", "--out folder")):
        assert main(["stiffness", *FAST, "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and word in err, err
    assert not calls


def test_memory_estimate_is_anchored_on_measured_peaks():
    from sole_fem.cli import memory_estimate, n_unknowns

    # benchmarks/bench_run_memory.py: 60 x 36 x 10 peaked at 2.49 GB (contact) and 1.56 GB (linear)
    assert n_unknowns((60, 36, 10)) == 74481
    assert memory_estimate((60, 36, 10), "contact_neo_hookean") / 2**20 == pytest.approx(2494, rel=0.01)
    assert memory_estimate((60, 36, 10), "linear_chain_rule") / 2**20 == pytest.approx(1563, rel=0.01)
    small, big = (memory_estimate(m, "contact_neo_hookean") for m in ((8, 5, 2), (100, 60, 20)))
    assert small < 100 * 2**20 and big > 20 * 2**30


def test_a_load_the_foam_cannot_carry_is_a_solver_failure_exit_3(tmp_path, capsys):
    """Valid input the contact solve cannot converge on (a 1e4 Pa foam under 3.9 t): one
    line saying the solver failed and what to try, exit 3, nothing written."""
    out = tmp_path / "sole.json"
    argv = ["stiffness", "--young", "1e4", "--mass", "3900", "--mesh", "4", "3", "2", "--out", str(out)]
    assert main(argv) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("softsole stiffness: solver failed: contact solve failed")
    assert "use a smaller load" in err[0]
    assert not out.exists()
