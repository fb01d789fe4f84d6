"""The FEM-on-gravel study refined where the stones touch (sole_fem.gravel_adaptive):
its levels against the uniform meshes, the refinement against the contact, its files
(coarse meshes). Its command-line checks are in tests/test_gravel_convergence.py."""

import json

import pytest

from sole_fem.gravel_adaptive import level_changes, markdown_adaptive, study_adaptive
from sole_fem.gravel_convergence import QUANTITIES, main, study_mesh

COARSE = (8, 5, 2)
LOADS = (0.5, 1.0, 2.0)


@pytest.fixture(scope="module")
def adaptive():
    return study_adaptive(COARSE, 2, ratios=LOADS, flat=False)


def test_adaptive_levels_reproduce_the_uniform_meshes(adaptive):
    """Level 0 is the base box mesh and level 1 (every column touched on this coarse
    bed, so every one split) the uniform 16 x 10 mesh, to solver precision; level 2
    leaves 3 columns with no stone under them at level 1 and is within 1 % of the
    uniform 32 x 20 mesh in every quantity."""
    lv = adaptive["results"]
    assert lv[1]["leaves_by_level"] == {"1": 160}
    assert lv[2]["leaves"] < 32 * 20 and lv[2]["max_leaf_level"] == 2
    for level, mesh, rtol in ((0, COARSE, 1e-6), (1, (16, 10, 2), 1e-6), (2, (32, 20, 2), 0.01)):
        uni = study_mesh(mesh, ratios=LOADS)
        for ra, ru in zip(lv[level]["rows"], uni["rows"], strict=True):
            for q in QUANTITIES:
                assert ra[q] == pytest.approx(ru[q], rel=rtol), (level, ra["fz_over_fz0"], q)


def test_adaptive_levels_resolve_the_stones(adaptive):
    """Each level cuts the stones' penetration between nodes at every load; every node
    in contact lies on a finest-level column (the refinement does not lag the contact);
    the largest change of the torque stiffness over the loads shrinks from one level to
    the next, and the reported last change is that of the last two levels."""
    lv = adaptive["results"]
    for a, b in zip(lv, lv[1:]):
        for ra, rb in zip(a["rows"], b["rows"], strict=True):
            assert rb["max_penetration_between_nodes_m"] < 0.85 * ra["max_penetration_between_nodes_m"]
    assert all(r["contact_nodes_off_finest"] == 0 and r["contact_nodes"] > 0 for lev in lv for r in lev["rows"])
    ch = [max(abs(c) for c in level_changes(a, b)["torque_stiffness_y"]) for a, b in zip(lv, lv[1:])]
    assert ch[1] < 0.5 * ch[0], ch
    assert adaptive["changes_last_two"]["torque_stiffness_y"]["max_abs"] == pytest.approx(ch[-1])


def test_refinement_covers_every_contact_node_at_every_load():
    """touching_leaves over several loads is the union of the loads' marks, and every
    leaf with a node in contact at any load is split in the refined mesh."""
    from sole_fem.contact import SoleContact
    from sole_fem.ground import GravelGround
    from sole_fem.material import Material
    from sole_fem.model import FZ0_DEFAULT
    from sole_fem.refine import ColumnMesh, refine_where_touching, touching_leaves

    cm = ColumnMesh((0.224, 0.13, 0.02), (11, 7, 2))
    sc = SoleContact(cm, Material(), model="neo_hookean", ground=GravelGround(seed=0, extent=(-0.15, 0.15, -0.1, 0.1)))
    res = [sc.solve(mu=[0, 0, r * FZ0_DEFAULT, 0, 0, 0]) for r in (0.25, 2.0)]
    marks = [touching_leaves(cm, sc, r) for r in res]
    union = touching_leaves(cm, sc, res)
    assert union == marks[0] | marks[1] and marks[1] - marks[0] and len(marks[0]) < len(cm.leaves)
    fine = refine_where_touching(cm, sc, res, ring=False)
    for r in res:
        for n in sc.node_ids[sc.bottom[r.active]]:
            for lv, i, j, k in cm.cells:
                corners = [cm._corners[(i * k + a * k, j * k + b * k)] for a in (0, 1) for b in (0, 1)]
                if n in corners:
                    assert (lv, i, j) in union and (lv, i, j) not in fine.leaves


def test_main_adaptive_writes_the_files(tmp_path):
    assert main(["--out", str(tmp_path), "--adaptive", "6,4,2", "1", "--ratios", "1", "--seed", "2"]) == 0
    data = json.loads((tmp_path / "gravel_adaptive_seed2.json").read_text())
    assert data["command"].endswith("--adaptive 6,4,2 1 --seed 2 --ratios 1")
    assert [lv["level"] for lv in data["results"]] == [0, 1] and data["seed"] == 2
    md = (tmp_path / "gravel_adaptive_seed2.md").read_text()
    assert "Made by `python -m sole_fem.gravel_convergence" in md and "Largest change between the last two levels" in md
    assert "finished when these files were written" not in md and data["levels_done"] == 1
    assert (tmp_path / "gravel_adaptive_seed2.png").stat().st_size > 1000
    # the files are written after every level; while levels are missing the Markdown says so
    assert "levels 0-1 of 3 finished when" in markdown_adaptive({**data, "levels": 3}, data["command"])
    # with F_z0 among the loads the flat / gravel ratio per level; without, no empty list
    flat = {**data, "flat_mesh": [12, 8, 2], "flat_torque_stiffness_y": 2000.0, "flat_torque_stiffness_x": 700.0}
    assert "flat / gravel at F_z0 per level: " in markdown_adaptive(flat, data["command"])
    for lv in flat["results"]:
        for row in lv["rows"]:
            row["fz_over_fz0"] = 0.5
    assert "(F_z0 is not among the loads)." in markdown_adaptive(flat, data["command"])


def test_adaptive_reports_every_level():
    seen = []
    study_adaptive(
        (6, 4, 2), 1, ratios=(1.0,), flat=False, on_level=lambda s: seen.append((s["levels_done"], len(s["results"])))
    )
    assert seen == [(0, 1), (1, 2)]
