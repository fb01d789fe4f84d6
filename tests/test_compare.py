import json

import numpy as np
import pytest

from cosim.cli import main


def test_compare_quick_writes_results_and_measures_the_models(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "--out", str(out), "--quick"]) == 0
    # a quick run says so: on stdout, in compare.json and in compare.md
    assert "quick run: coarse 8 x 5 x 2 mesh" in capsys.readouterr().out
    assert json.loads((out / "compare.json").read_text())["quick"] is True
    assert "**Quick run**" in (out / "compare.md").read_text()
    for name in (
        "compare.json",
        "compare.md",
        "force_compression.png",
        "cop_tilt.png",
        "rotational_stiffness.png",
        "gravel_pressure.png",
    ):
        assert (out / name).stat().st_size > 100
    res = json.loads((out / "compare.json").read_text())
    err = res["errors"]
    # the fitted k_f law reproduces the FEM's rotational stiffness on flat ground (it
    # was fitted there), the paper's law does not
    assert err["dcop_dtheta_rel"]["fitted"]["max"] < 0.05
    assert err["dcop_dtheta_rel"]["paper"]["max"] > 0.5
    # on flat ground with a centred CoP, dCoP/dθ falls with F_z (k_f < 1 above F_z0)
    kf = dict(zip(res["k_ratios"], res["kf_fem"]))
    assert kf[1.0] == pytest.approx(1.0) and kf[2.0] < 0.75 and kf[0.5] > 1.5
    # compression: J(μ0) is exact at F_z0 and the FEM curve is monotonic
    c = np.array(res["compression_fem_m"])
    assert np.all(np.diff(c) < 0)
    assert res["gravel"]["contact_fraction"] < 1.0
    assert "| compression_mm" in (out / "compare.md").read_text()


def test_compare_needs_out(capsys):
    with pytest.raises(SystemExit):
        main(["compare"])


def test_compare_checks_out_and_seed_before_any_work(tmp_path, capsys, monkeypatch):
    from sole_fem import compare

    monkeypatch.setattr(compare, "run_compare", lambda *a, **k: pytest.fail("the FEM ran"))
    (tmp_path / "f").write_text("x")
    assert main(["compare", "--out", str(tmp_path / "f"), "--quick"]) == 2
    assert f"--out '{tmp_path / 'f'}' is an existing file" in capsys.readouterr().err
    assert main(["compare", "--out", "", "--quick"]) == 2
    assert "--out is empty" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["compare", "--out", str(tmp_path / "o"), "--seed", "-3"])
