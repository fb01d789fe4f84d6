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
