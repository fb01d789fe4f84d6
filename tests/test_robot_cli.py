"""``softsole model``."""

import json

from cosim.cli import main


def test_model_json(capsys):
    assert main(["model", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert abs(out["total_mass_kg"] - 39.0) < 0.1
    assert (out["nq"], out["nv"]) == (41, 40)
    assert len(out["joint_names"]) == 34 and out["joint_names"][0] == "R_HIP_Y"
    assert 0.76 <= out["com_height_half_sitting_m"] <= 0.80
    assert out["foot_size_m"] == {"length": 0.224, "width": 0.13}
    assert out["sole_thickness_m"] == 0.02
    assert out["frames"]["r_sole"]["origin_in_body_m"] == [0.0, 0.0, -0.093]
    assert set(out["frames"]) == {"r_sole", "l_sole", "r_ankle_ft", "l_ankle_ft", "pelvis_imu"}


def test_model_bad_table_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\nname = 'x'\n")
    assert main(["model", "--table", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "missing section" in err and "\n" == err[-1] and err.count("\n") == 1


def test_model_write_urdf_is_checked_first(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert main(["model", "--write-urdf", str(tmp_path / "f" / "robot.urdf")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--write-urdf folder" in err and "is an existing file" in err
