"""ControllerConfig: TOML round trip, partial files, unknown keys and bad values."""
import dataclasses

import pytest

from walking_control.config import ControllerConfig


def test_defaults_are_the_papers():
    c = ControllerConfig()
    c.validate()
    assert c.admittance.lambda_a == -200.0
    assert tuple(c.zmp_com.poles) == (-4.0, -4.0, -3.0) and c.zmp_com.omega_pole
    assert c.zmp_com.tp == 0.11 and c.zmp_com.window == 0.4
    assert c.controller.dt == 0.005 and c.zmp_com.com_height == 0.78


def test_toml_round_trip_preserves_every_value(tmp_path):
    c = ControllerConfig()
    c.wbc = dataclasses.replace(c.wbc, w_com=42.0, max_iter=77, torso_frame="torso")
    c.admittance = dataclasses.replace(c.admittance, rate_limit=(0.01, 0.02, 0.03, 0.4, 0.5, 0.6))
    c.observer = dataclasses.replace(c.observer, velocity_cutoff_hz=7.5)
    c.controller = dataclasses.replace(c.controller, kf_law="fitted")
    path = c.save(tmp_path / "ctrl.toml")
    back = ControllerConfig.load(path)
    assert back == c
    assert isinstance(back.admittance.rate_limit, tuple)
    assert back.wbc.max_iter == 77 and isinstance(back.wbc.max_iter, int)
    assert not list(tmp_path.glob(".ctrl.toml.*"))  # no temporary file left behind


def test_partial_file_keeps_defaults(tmp_path):
    p = tmp_path / "partial.toml"
    p.write_text("[wbc]\nw_foot = 500\n[zmp_com]\ntp = 0.2\n")
    c = ControllerConfig.load(p)
    assert c.wbc.w_foot == 500.0 and isinstance(c.wbc.w_foot, float)
    assert c.zmp_com.tp == 0.2
    assert c.admittance == ControllerConfig().admittance


@pytest.mark.parametrize("text, match", [
    ("[wbc]\nw_fot = 1.0\n", r"unknown key\(s\) \['w_fot'\] in \[wbc\]; allowed"),
    ("[wbcc]\nw_foot = 1.0\n", r"unknown configuration section\(s\) \['wbcc'\]"),
    ("[wbc]\nw_foot = 'heavy'\n", r"wbc.w_foot must be a number"),
    ("[wbc]\nmax_iter = 2.5\n", r"wbc.max_iter must be an integer"),
    ("[controller]\nkf_law = 'magic'\n", r"controller.kf_law must be one of"),
    ("[observer]\ndt = 0.01\n", r"observer.dt = 0.01 s differs from controller.dt"),
    ("[zmp_com]\ncom_height = 0.7\n", r"com_height .* differs"),
    ("[admittance]\nlambda_a = 5.0\n", r"lambda_a must be a negative"),
    ("wbc = 3\n", r"\[wbc\] must be a table"),
    ("[wbc\n", r"not valid TOML"),
])
def test_bad_files_are_clear_errors(tmp_path, text, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        ControllerConfig.load(p)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        ControllerConfig.load(tmp_path / "nope.toml")
