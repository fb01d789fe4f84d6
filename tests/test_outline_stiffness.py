"""sole_fem.outline_stiffness and ``softsole stiffness --outline``: K6 of a sole of any
outline, its convergence, its limit the box, and the CLI."""

import json

import numpy as np
import pytest
from test_outline import FOOT_MM, HOLE_MM, write_csv, write_dxf, write_svg

from cosim.cli import main
from sole_fem.linear import plate_stiffness
from sole_fem.material import Material
from sole_fem.mesh import box_mesh, rounded_rectangle
from sole_fem.outline import Outline
from sole_fem.outline_stiffness import compute_outline_stiffness, outline_K6, run_outline_study, scaled_change

COARSE = ["--element-size", "0.02", "--layers", "2", "--jacobian", "linear_chain_rule"]


def _foot(hole=False):
    rings = [np.array(FOOT_MM) * 1e-3] + ([np.array(HOLE_MM) * 1e-3] if hole else [])
    return Outline.from_rings(rings)


def test_svg_dxf_and_csv_of_one_shape_give_the_same_K6(tmp_path, capsys):
    files = [
        write_svg(tmp_path / "foot.svg", [FOOT_MM, HOLE_MM]),
        write_dxf(tmp_path / "foot.dxf", [FOOT_MM, HOLE_MM]),
        write_csv(tmp_path / "foot.csv", [FOOT_MM[::-1], HOLE_MM], scale=1e-3),
    ]
    K = []
    for f in files:
        units = ["--outline-units", "m"] if f.suffix == ".csv" else []
        assert main(["stiffness", "--json", "--outline", str(f), *units, *COARSE]) == 0
        d = json.loads(capsys.readouterr().out)
        K.append(np.array(d["K6"]))
        assert d["outline"]["n_holes"] == 1 and d["mesh"]["type"] == "hex"
    for k in K[1:]:
        assert np.max(np.abs(k - K[0])) <= 1e-9 * np.max(np.abs(K[0]))
    assert np.all(np.linalg.eigvalsh(K[0]) > 0)


@pytest.mark.parametrize("hole", [False, True], ids=["foot_with_instep", "foot_with_hole"])
def test_non_convex_outlines_mesh_and_converge(hole):
    study = run_outline_study(_foot(hole), 0.02, levels=range(2, 6))
    # the box's criterion: within 1 % of the next level and of the finest, reached by level 4
    assert study.chosen is not None and study.chosen <= 4, study.to_dict()
    i4 = study.levels.index(4)
    assert study.change_to_next[i4] < 0.01
    assert study.change_to_next[-1] < 0.5 * study.change_to_next[0]  # the changes shrink
    K = study.K6[-1]
    area = _foot(hole).area
    # a bed-of-springs sanity bound: k_z between the pure-compression and free-bulging limits
    E, nu, H = 0.32e6, 0.31, 0.02
    assert E * area / H < K[2, 2] < E * (1 - nu) / ((1 + nu) * (1 - 2 * nu)) * area / H


def test_a_hole_softens_the_sole_by_about_its_area():
    k_full, _ = outline_K6(_foot(False), 0.02, 0.01, 4)
    k_hole, _ = outline_K6(_foot(True), 0.02, 0.01, 4)
    ratio = k_hole[2, 2] / k_full[2, 2]
    a_ratio = _foot(True).area / _foot(False).area
    assert ratio < 1 and abs(ratio - a_ratio) < 0.02  # the cut-out's rim adds a little edge softening


def test_rounded_rectangle_tends_to_the_box_as_the_radius_vanishes():
    K_box = plate_stiffness(Material(), box_mesh(0.224, 0.13, 0.02, 22, 13, 4))
    radii = (0.04, 0.02, 0.01, 0.0)
    d = [
        scaled_change(
            outline_K6(Outline.from_rings([rounded_rectangle(0.224, 0.13, r, n_arc=6)]), 0.02, 0.01, 4)[0], K_box
        )
        for r in radii
    ]
    assert d[0] > d[1] > d[2] > d[3]
    # the corners' lost area goes as r^2: halving r divides the difference by ~4 while it is large
    assert 2.5 < d[0] / d[1] < 5.5
    assert d[3] < 0.01  # two converged meshes of one rectangle: within the 1 % criterion


def test_reference_point_moves_K6_as_a_rigid_body_transform():
    o = _foot(False)
    a = compute_outline_stiffness(o, element_size=0.02, layers=2, jacobian_method="linear_chain_rule")
    b = compute_outline_stiffness(o, element_size=0.02, layers=2, jacobian_method="linear_chain_rule", origin="file")
    r = np.array([*(-o.centroid), 0.0])  # the file's origin in the centroid frame
    A = np.eye(6)
    A[0:3, 3:6] = [[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]]  # t_0 = t_r + r × θ
    np.testing.assert_allclose(b.K6, A.T @ a.K6 @ A, rtol=0, atol=1e-7 * np.abs(a.K6).max())
    assert a.sole_model.meta["outline"]["origin"] == "centroid"
    np.testing.assert_allclose(a.sole_model.meta["outline"]["origin_in_file_m"], o.centroid)


def test_contact_jacobian_on_an_outline_and_the_sole_model(tmp_path):
    r = compute_outline_stiffness(_foot(True), element_size=0.02, layers=2)
    J, K6 = r.J, r.K6
    assert J[2, 2] < 0 and J[3, 4] > 0 and J[4, 3] < 0 and r.delta0[2] < 0
    # at the nominal load the contact sole is close to the bonded linear one (no lift-off at a
    # centred CoP): the compression within 10 % of K6's
    assert r.delta0[2] == pytest.approx(-np.linalg.solve(K6, [0, 0, r.fz0, 0, 0, 0])[2], rel=0.1)
    m = r.sole_model
    assert (m.length, m.width) == pytest.approx(_foot(True).size)
    out = tmp_path / "sole.json"
    m.to_json(out)
    from sole_fem.model import SoleModel

    back = SoleModel.from_json(out)
    assert len(back.meta["outline"]["holes"]) == 1
    np.testing.assert_allclose(back.K6, K6)


def test_cli_text_output_and_convergence_check(tmp_path, capsys):
    f = write_csv(tmp_path / "foot.csv", [FOOT_MM])
    assert main(["stiffness", "--outline", str(f), *COARSE, "--check-convergence", "--young", "0.64e6"]) == 0
    text = capsys.readouterr().out
    assert "convergence: K6 changes by" in text and "centroid" in text and "hex elements" in text
    assert main(["stiffness", "--json", "--outline", str(f), *COARSE, "--check-convergence"]) == 0
    d = json.loads(capsys.readouterr().out)
    c = d["convergence"]
    assert c["next_mesh"]["layers"] == 3 and 0 < c["max_scaled_change"] < 0.1


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--size", "0.2", "0.1", "0.02"], "--size does not apply"),
        (["--mesh", "4", "4", "2"], "--mesh does not apply"),
        (["--layers", "2.5"], "--layers must be an integer"),
        (["--thickness", "0.3"], "thickness H = 0.3"),
        (["--element-size", "-1"], "element_size"),
        (["--outline-units", "in"], "units"),
    ],
)
def test_cli_bad_values_are_one_line_errors(tmp_path, capsys, argv, word):
    f = write_dxf(tmp_path / "foot.dxf", [FOOT_MM])
    assert main(["stiffness", "--outline", str(f), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("softsole stiffness: error:") and word in err, err


@pytest.mark.parametrize("bad", ["open", "crossing", "flat", "hole_outside"])
def test_cli_bad_outline_exits_2_with_one_line(tmp_path, capsys, bad):
    sq = [(0, 0), (100, 0), (100, 50), (0, 50)]
    if bad == "open":
        f = write_svg(tmp_path / "o.svg", [sq], closed=False)
    elif bad == "crossing":
        f = write_dxf(tmp_path / "o.dxf", [[(0, 0), (100, 50), (100, 0), (0, 30)]])
    elif bad == "flat":
        f = write_csv(tmp_path / "o.csv", [[(0, 0), (50, 0), (100, 0)]])
    else:
        f = write_csv(tmp_path / "o.csv", [sq, [(150, 10), (160, 10), (160, 20)]])
    assert main(["stiffness", "--outline", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f.name in err, err


def test_options_of_the_outline_are_refused_for_the_box(capsys):
    assert main(["stiffness", "--thickness", "0.02"]) == 2
    assert "--outline FILE only" in capsys.readouterr().err
