import json
import subprocess
import sys

import numpy as np
import pytest

from sole_fem.model import (
    FZ0_DEFAULT,
    SoleModel,
    dmu_dwrench,
    mu_of_wrench,
    wrench_of_mu,
)


def _spd_K6(seed=0):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(6, 6))
    return np.diag([1.7e5, 1.7e5, 6.2e5, 850.0, 2500.0, 970.0]) + 5.0 * (A @ A.T)


def test_fz0_is_half_the_robot_weight():
    assert FZ0_DEFAULT == pytest.approx(39.0 * 9.81 / 2)


def test_from_K6_chain_rule_rows_and_finite_differences():
    K6 = _spd_K6()
    fz0 = 191.295
    s = SoleModel.from_K6(K6, fz0, 0.224, 0.13, 0.02)
    J = s.J
    np.testing.assert_allclose(J[:3], -K6[:3])
    np.testing.assert_allclose(J[3], K6[4] / fz0)
    np.testing.assert_allclose(J[4], -K6[3] / fz0)
    np.testing.assert_allclose(J[5], -K6[5])
    # δ0 solves w0 = -K6 δ0
    np.testing.assert_allclose(-K6 @ s.delta0, [0, 0, fz0, 0, 0, 0], atol=1e-9)
    # finite differences of μ(w0 - K6 (δ - δ0)) around δ0
    w0 = np.array([0, 0, fz0, 0, 0, 0.0])
    J_fd = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1e-7
        J_fd[:, j] = (mu_of_wrench(w0 - K6 @ e) - mu_of_wrench(w0 + K6 @ e)) / 2e-7
    np.testing.assert_allclose(J, J_fd, rtol=1e-6, atol=1e-6 * np.abs(J).max())


def test_sign_conventions_of_docs_sole_model():
    s = SoleModel.default()
    assert s.J[2, 2] < 0  # pushing down raises F_z
    assert s.J[3, 4] > 0  # toe down moves the CoP forward
    assert s.J[4, 3] < 0  # left side up moves the CoP right
    assert s.delta0[2] < 0
    assert s.fz0 == pytest.approx(FZ0_DEFAULT)
    assert (s.length, s.width, s.thickness) == (0.224, 0.13, 0.02)


def test_mu_wrench_round_trip_and_jacobian():
    w = np.array([3.0, -2.0, 150.0, 4.0, -6.0, 0.7])
    np.testing.assert_allclose(wrench_of_mu(mu_of_wrench(w)), w, rtol=1e-13)
    mu = mu_of_wrench(w)
    assert mu[3] == pytest.approx(6.0 / 150.0) and mu[4] == pytest.approx(4.0 / 150.0)
    D = dmu_dwrench(w)
    D_fd = np.column_stack([(mu_of_wrench(w + h) - mu_of_wrench(w - h)) / 2e-6 for h in np.eye(6) * 1e-6])
    np.testing.assert_allclose(D, D_fd, rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError, match="positive normal force"):
        mu_of_wrench([0, 0, -1.0, 0, 0, 0])


def test_kf_laws_and_J_at():
    s = SoleModel.from_K6(_spd_K6(), 200.0, 0.2, 0.1, 0.02)
    assert s.kf(200.0, "dsp") == 1.0
    assert s.kf(50.0, "dsp") == 0.5 and s.kf(500.0, "dsp") == 1.5
    assert s.kf(240.0, "dsp") == pytest.approx(1.2)
    assert s.kf(10.0, "ssp") == 0.9
    Ja = s.J_at(240.0, "dsp")
    np.testing.assert_allclose(Ja[:, :3], s.J[:, :3])
    np.testing.assert_allclose(Ja[:, 3:], 1.2 * s.J[:, 3:])
    assert not s.has_fitted_law
    with pytest.raises(ValueError, match="no fitted"):
        s.kf(100.0, "fitted")
    with pytest.raises(ValueError, match="phase"):
        s.kf(100.0, "flight")
    with pytest.raises(ValueError, match="finite"):
        s.kf(np.nan, "dsp")
    s.fz_law["fitted"] = {"kind": "table", "fz_over_fz0": [0.0, 1.0, 2.0], "kf": [0.2, 1.0, 1.4]}
    s2 = SoleModel.from_dict(s.to_dict())
    assert s2.kf(100.0, "fitted") == pytest.approx(0.6)
    assert s2.kf(1000.0, "fitted") == pytest.approx(1.4)
    s2.fz_law["fitted"] = {"kind": "power", "exponent": 0.5, "kf_min": 0.3, "kf_max": 2.0}
    assert s2.kf(800.0, "fitted") == pytest.approx(2.0)
    assert s2.kf(50.0, "fitted") == pytest.approx(0.5)


def test_json_round_trip(tmp_path):
    s = SoleModel.default()
    p = tmp_path / "sole.json"
    s.to_json(p)
    assert [f.name for f in tmp_path.iterdir()] == ["sole.json"]  # no temp file left
    s2 = SoleModel.from_json(p)
    for name in ("K6", "J", "delta0"):
        np.testing.assert_array_equal(getattr(s2, name), getattr(s, name))
    assert s2.fz_law == s.fz_law and s2.meta == s.meta and s2.fz0 == s.fz0
    assert json.loads(p.read_text())["K6"] == s.K6.tolist()


def test_bad_inputs(tmp_path):
    K6 = _spd_K6()
    good = SoleModel.from_K6(K6, 200.0, 0.2, 0.1, 0.02).to_dict()
    cases = [
        ({"length": 0.0}, "length"),
        ({"fz0": -1.0}, "fz0"),
        ({"K6": np.eye(5).tolist()}, "shape"),
        ({"K6": (-np.eye(6)).tolist()}, "positive definite"),
        ({"K6": (np.eye(6) + np.triu(np.ones((6, 6)), 1)).tolist()}, "symmetric"),
        ({"J": (-np.array(good["J"])).tolist()}, "J[2,2]"),
        ({"delta0": [0, 0, 1e-3, 0, 0, 0]}, "delta0"),
        ({"delta0": [0, 0, np.nan, 0, 0, 0]}, "finite"),
        ({"fz_law": {"paper": {"kf_min": 2.0, "kf_max": 1.0, "kf_ssp": 0.9}}}, "kf_min"),
        ({"fz_law": {"paper": {"kf_min": 0.5, "kf_max": 1.5, "kf_ssp": 0.9}, "fitted": {"kind": "spline"}}}, "kind"),
    ]
    for change, word in cases:
        d = dict(good, **change)
        with pytest.raises(ValueError) as exc:
            SoleModel.from_dict(d)
        assert word in str(exc.value), (change, str(exc.value))
    with pytest.raises(ValueError, match="unknown sole model keys"):
        SoleModel.from_dict(dict(good, colour=1))
    with pytest.raises(ValueError, match="missing"):
        SoleModel.from_dict({"length": 1.0})
    with pytest.raises(ValueError, match="not found"):
        SoleModel.from_json(tmp_path / "nope.json")
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(ValueError, match="not valid JSON"):
        SoleModel.from_json(tmp_path / "bad.json")


def test_importing_model_does_not_import_scikit_fem():
    code = (
        "import sys; import sole_fem.model as m; m.SoleModel.default(); "
        "print('skfem' in sys.modules, 'scipy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_errors_of_a_sole_model_file_name_the_file(tmp_path):
    good = SoleModel.default().to_dict()
    bad = dict(good, K6=[[1.0] * 6] * 6)  # not positive definite
    p = tmp_path / "broken_sole.json"
    p.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match=r"sole model file .*broken_sole.json: K6 must be positive definite"):
        SoleModel.from_json(p)
    with pytest.raises(ValueError, match=r"sole model file .*soles_dir cannot be read"):
        (tmp_path / "soles_dir").mkdir()
        SoleModel.from_json(tmp_path / "soles_dir")
