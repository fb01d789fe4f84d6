import json

import numpy as np
import pytest

from cosim.cli import main


def test_compare_quick_writes_results_and_measures_the_models(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "--out", str(out), "--quick"]) == 0
    for name in ("compare.json", "compare.md", "force_compression.png", "cop_tilt.png",
                 "rotational_stiffness.png", "gravel_pressure.png"):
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
