"""Sole meshes refined by a quadtree of columns: hanging nodes, contact on gravel."""

import numpy as np
import pytest

from sole_fem.contact import SoleContact
from sole_fem.ground import GravelGround
from sole_fem.material import Material
from sole_fem.mesh import box_mesh
from sole_fem.model import FZ0_DEFAULT
from sole_fem.refine import ColumnMesh, face_penetration, refine_where_touching

SIZE = (0.224, 0.13, 0.02)
BASE = (11, 7, 2)
GRAVEL = GravelGround(seed=0, extent=(-0.15, 0.15, -0.1, 0.1))


def _partly_refined():
    cm = ColumnMesh(SIZE, BASE)
    for leaf in [(0, 5, 3), (0, 6, 3)]:
        cm.split(leaf)
    cm.split((1, 10, 6))  # a level-2 leaf: balance splits its neighbours
    cm._build()
    return cm


def test_unrefined_columns_are_the_box_mesh():
    cm = ColumnMesh(SIZE, BASE)
    assert not cm.hanging and len(cm.leaves) == 77
    a = SoleContact(box_mesh(*SIZE, *BASE), Material(), model="neo_hookean", ground=GRAVEL)
    b = SoleContact(cm, Material(), model="neo_hookean", ground=GRAVEL)
    ra, rb = (s.solve(mu=[0, 0, FZ0_DEFAULT, 0.01, 0, 0]) for s in (a, b))
    np.testing.assert_allclose(rb.delta, ra.delta, atol=1e-12 * np.abs(ra.delta).max())
    assert ra.active.sum() == rb.active.sum()


def test_hanging_nodes_pass_the_patch_test():
    """A partly refined mesh (2:1 balanced, hanging nodes at coarse edge midpoints):
    the constraints reproduce any linear field exactly, and a uniform strain leaves no
    out-of-balance force on the independent nodes inside the sole; its bonded plate
    stiffness stays within 1 % of the unrefined mesh's."""
    cm = _partly_refined()
    assert len(cm.hanging) > 0 and cm.max_level == 2
    levels = {lv for lv, _, _ in cm.leaves}
    assert levels == {0, 1, 2}
    T = cm.constraints()
    X = cm.mesh.p.T
    A = np.array([[1e-3, 2e-4, -5e-4], [3e-4, -2e-3, 1e-4], [-2e-4, 4e-4, 1.5e-3]])
    u_all = (X @ A.T + [1e-4, -2e-4, 3e-4]).ravel()
    ind = cm.independent()
    u_ind = u_all.reshape(-1, 3)[ind].ravel()
    np.testing.assert_allclose(T @ u_ind, u_all, atol=1e-15)
    sc = SoleContact(cm, Material(), model="linear")
    f = sc.fe.internal_force(u_ind, sc.law)
    inner = np.setdiff1d(np.arange(len(ind)), np.concatenate([sc.top, sc.bottom]))
    side = np.isclose(np.abs(sc.X[:, 0]), SIZE[0] / 2) | np.isclose(np.abs(sc.X[:, 1]), SIZE[1] / 2)
    inner = inner[~side[inner]]
    assert inner.size > 0
    fi = f.reshape(-1, 3)[inner]
    assert np.abs(fi).max() <= 1e-9 * np.abs(f).max()
    K_ref = SoleContact(box_mesh(*SIZE, *BASE), Material()).bonded_plate_stiffness()
    K = sc.bonded_plate_stiffness()
    np.testing.assert_allclose(np.diag(K), np.diag(K_ref), rtol=0.01)


def test_refining_where_stones_touch_resolves_them():
    """On gravel at F_z0, the coarse mesh's bottom faces let stones poke through between
    their nodes by millimetres; two refinements where the ground touches (contact
    nodes, or ground above a face between its nodes) cut the worst penetration by more
    than 3x, with fewer than the columns of a uniform refinement."""
    cm = ColumnMesh(SIZE, BASE)
    worst = []
    for level in range(3):
        sc = SoleContact(cm, Material(), model="neo_hookean", ground=GRAVEL)
        res = sc.solve(mu=[0, 0, FZ0_DEFAULT, 0, 0, 0])
        assert res.wrench[2] == pytest.approx(FZ0_DEFAULT, rel=1e-9)
        worst.append(face_penetration(cm, sc, res).max())
        if level < 2:
            cm = refine_where_touching(cm, sc, res, ring=False)
    assert worst[0] > 1e-3 and worst[2] < worst[0] / 3, worst
    assert len(cm.leaves) < 77 * 16
