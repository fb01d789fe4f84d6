"""ControllerConfig: TOML round trip, partial files, unknown keys and bad values."""

import dataclasses

import pytest

from walking_control.config import PRESETS, ControllerConfig, controller_preset


def test_the_paper_preset_is_the_papers():
    c, name = controller_preset("paper")
    assert name == "paper"
    assert c.admittance.lambda_a == -200.0 and c.admittance.jacobian == "nominal"
    assert c.controller.kf_law == "paper"
    assert c.wpg.online is False and c.odometry.anchors == "plan"
    assert c.observer.sole_deflection is False and c.zmp_com.adapt_gains is False
    assert tuple(c.zmp_com.poles) == (-4.0, -4.0, -3.0) and c.zmp_com.omega_pole
    assert c.zmp_com.tp == 0.11 and c.zmp_com.window == 0.4
    assert c.controller.dt == 0.005 and c.zmp_com.com_height == 0.78


def test_the_default_preset_differs_from_the_paper_only_where_documented():
    default, name = controller_preset(None)
    assert name == "default" and default == ControllerConfig()
    paper, _ = controller_preset("paper")
    differ = {
        (sec, key)
        for sec, table in default.to_dict().items()
        for key, v in table.items()
        if paper.to_dict()[sec][key] != v
    }
    assert differ == {
        ("controller", "kf_law"),
        ("wpg", "online"),
        ("odometry", "anchors"),
        ("observer", "sole_deflection"),
        ("admittance", "lambda_a"),
        ("tp_estimator", "enabled"),
    }
    assert default.admittance.lambda_a == -50.0 and default.controller.kf_law == "fitted"
    # the gains of the paper stay the default's
    assert tuple(default.zmp_com.poles) == (-4.0, -4.0, -3.0) and default.zmp_com.tp == 0.11


def test_controller_preset_refuses_unknown_names(tmp_path):
    assert PRESETS == ("default", "paper")
    with pytest.raises(ValueError, match="controller 'fast' is unknown"):
        controller_preset("fast")
    with pytest.raises(ValueError, match="unknown"):
        controller_preset(str(tmp_path / "missing.toml"))
    f = tmp_path / "mine.toml"
    f.write_text("[admittance]\nlambda_a = -30.0\n")
    c, name = controller_preset(str(f))
    assert c.admittance.lambda_a == -30.0 and name == str(f)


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


@pytest.mark.parametrize(
    "text, match",
    [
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
    ],
)
def test_bad_files_are_clear_errors(tmp_path, text, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        ControllerConfig.load(p)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        ControllerConfig.load(tmp_path / "nope.toml")


@pytest.mark.parametrize(
    "text, match",
    [
        ("[admittance]\nlambda_a = -1e12\n", r"admittance.lambda_a must be in \(-400, 0\) 1/s \(\|lambda_a dt\| < 2"),
        ("[admittance]\nlambda_a = -400.0\n", r"admittance.lambda_a must be in \(-400, 0\) 1/s"),
        ("[admittance]\nleak_time_constant = -0.2\n", r"leak_time_constant must be a positive number"),
        ("[admittance]\nleak_time_constant = 0.004\n", r"admittance.leak_time_constant must be at least one tick"),
        ("[tp_estimator]\nmemory = 0.001\n", r"tp_estimator.memory must be at least one tick \(>= controller.dt"),
        ("[tp_estimator]\nband_hz = 100.0\n", r"tp_estimator.band_hz must be below the Nyquist frequency .* = 100 Hz"),
        ("[observer]\nvelocity_cutoff_hz = 120.0\n", r"observer.velocity_cutoff_hz must be below the Nyquist"),
        (
            "[zmp_com]\npoles = [-4.0, -4.0, -500.0]\n",
            r"zmp_com.poles .* make the loop sampled at dt = 0.005 s unstable",
        ),
        ("[zmp_com]\ntp = -0.11\n", r"tp must be a positive"),
        ("[zmp_com]\nwindow = 0.004\n", r"zmp_com.window must be longer than one tick"),
    ],
)
def test_values_outside_the_physical_ranges_are_refused_naming_the_file(tmp_path, text, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=match) as info:
        ControllerConfig.load(p)
    msg = str(info.value)
    assert msg.startswith(f"controller configuration {p}: ") and "\n" not in msg, msg


def test_values_just_inside_the_ranges_are_accepted(tmp_path):
    p = tmp_path / "edge.toml"
    p.write_text(
        "[admittance]\nlambda_a = -399.0\nleak_time_constant = 0.005\n"
        "[tp_estimator]\nmemory = 0.005\nband_hz = 99.0\n"
        "[observer]\nvelocity_cutoff_hz = 99.0\n"
        "[zmp_com]\npoles = [-4.0, -4.0, -390.0]\nwindow = 0.006\n"
    )
    c = ControllerConfig.load(p)
    assert c.admittance.lambda_a == -399.0 and c.zmp_com.poles == (-4.0, -4.0, -390.0)


def test_the_tick_ranges_follow_controller_dt(tmp_path):
    p = tmp_path / "slow.toml"
    ticks = "dt = 0.01\n"
    p.write_text(
        f"[controller]\n{ticks}[zmp_com]\n{ticks}[observer]\n{ticks}[wbc]\n{ticks}[wpg]\n{ticks}"
        "[admittance]\nlambda_a = -199.0\n"
    )
    assert ControllerConfig.load(p).admittance.lambda_a == -199.0
    p.write_text(p.read_text().replace("-199.0", "-201.0"))
    with pytest.raises(ValueError, match=r"must be in \(-200, 0\) 1/s .* controller.dt = 0.01 s"):
        ControllerConfig.load(p)


def test_shipped_presets_and_defaults_are_inside_the_ranges():
    for name in PRESETS:
        controller_preset(name)[0].validate()
    ControllerConfig().validate()
