import numpy as np
import pytest

from sole_fem.export import (
    element_stress,
    fem_data,
    hex8_elements,
    surface_triangles,
    to_fem_interface,
    von_mises,
    write_vtk,
)
from sole_fem.linear import assemble, condense_plate
from sole_fem.material import Material
from sole_fem.mesh import box_mesh, outline_mesh, rounded_rectangle

SOLE = (0.224, 0.13, 0.02)


@pytest.fixture(scope="module")
def small():
    mesh = box_mesh(*SOLE, 6, 4, 2)
    return assemble(mesh, Material())


def _closed_outward(P, T):
    a, b, c = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    volume = np.sum(np.einsum("ij,ij->i", a, np.cross(b, c))) / 6  # divergence theorem
    edges = np.sort(np.vstack([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return volume, counts


def test_hex8_corner_order_is_c3d8(small):
    P = small.mesh.p.T
    H = hex8_elements(small.mesh)
    e = lambda i, j: P[H[:, j]] - P[H[:, i]]  # noqa: E731
    assert np.all(e(0, 1)[:, 0] > 0) and np.allclose(e(0, 1)[:, 1:], 0)
    assert np.all(e(0, 3)[:, 1] > 0) and np.allclose(e(0, 3)[:, [0, 2]], 0)
    assert np.all(e(0, 4)[:, 2] > 0) and np.allclose(e(0, 4)[:, :2], 0)
    np.testing.assert_allclose(e(0, 2), e(0, 1) + e(0, 3), atol=1e-15)
    np.testing.assert_allclose(e(0, 6), e(0, 2) + e(0, 4), atol=1e-15)


@pytest.mark.parametrize("kind", ["hex", "wedge"])
def test_surface_triangles_are_closed_and_outward(kind, small):
    if kind == "hex":
        mesh = small.mesh
        volume = np.prod(SOLE)
    else:
        mesh = outline_mesh(rounded_rectangle(0.224, 0.13, 0.03), 0.02, h=0.015, nz=2)
        from sole_fem.linear import make_basis

        volume = make_basis(mesh).dx.sum()
    T = surface_triangles(mesh)
    vol, counts = _closed_outward(mesh.p.T, T)
    assert vol == pytest.approx(volume, rel=1e-12)
    assert np.all(counts == 2)


def test_fem_interface_fields_and_rigid_body_modes(small):
    data = fem_data(small)
    n = small.n_nodes
    assert data["nodes"]["Position"].shape == (n, 3)
    assert data["massMatrix"].shape == data["stiffnessMatrix"].shape == (3 * n, 3 * n)
    weights = {s["Name"]: s["NodeWeights"] for s in data["nodeSets"]}
    assert weights["top"].sum() == pytest.approx(SOLE[0] * SOLE[1], rel=1e-12)
    assert weights["bottom"].sum() == pytest.approx(SOLE[0] * SOLE[1], rel=1e-12)

    fem = to_fem_interface(small)
    assert fem.NumberOfNodes() == n
    np.testing.assert_allclose(
        fem.GetNodeWeightsFromSurfaceAreas(small.top, normalizeWeights=False).sum(), SOLE[0] * SOLE[1]
    )
    fem.ComputeEigenmodes(4, excludeRigidBodyModes=6, useSparseSolver=False)
    ev = np.sort(np.abs(fem.eigenValues))
    # exactly six rigid-body modes of the free-free sole, then elastic ones
    assert np.all(ev[:6] < 1e-8 * ev[6]) and ev[6] > 0
    assert fem.modeBasis["matrix"].shape == (3 * n, 4)


def test_uniaxial_compression_stress_with_zero_poisson():
    mat = Material(nu=0.0)
    mesh = box_mesh(*SOLE, 6, 4, 2)
    cond = condense_plate(assemble(mesh, mat, with_mass=False))
    dz = -1e-3
    s = element_stress(mesh, mat, cond.displacement([0, 0, dz, 0, 0, 0]))
    np.testing.assert_allclose(s[:, 2], mat.E * dz / SOLE[2], rtol=1e-9)
    np.testing.assert_allclose(s[:, [0, 1, 3, 4, 5]], 0.0, atol=1e-9 * mat.E * abs(dz) / SOLE[2])
    np.testing.assert_allclose(von_mises(s), abs(mat.E * dz / SOLE[2]), rtol=1e-9)


def test_write_vtk_atomic_and_readable(tmp_path, small):
    import meshio

    cond = condense_plate(small)
    u = cond.displacement([0, 0, -1e-3, 0, 0.01, 0])
    out = write_vtk(tmp_path / "sole.vtu", small.mesh, u, Material())
    assert [f.name for f in tmp_path.iterdir()] == ["sole.vtu"]
    back = meshio.read(out)
    np.testing.assert_allclose(back.points, small.mesh.p.T + u.reshape(-1, 3))
    assert back.cells[0].type == "hexahedron"
    assert back.cell_data["von_mises"][0].shape == (small.n_elements,)
    with pytest.raises(ValueError, match=".vtu"):
        write_vtk(tmp_path / "sole.vtk", small.mesh, u)
    with pytest.raises(ValueError, match="shape"):
        write_vtk(tmp_path / "x.vtu", small.mesh, u[:-1])


def test_export_needs_mass_matrix():
    mats = assemble(box_mesh(*SOLE, 2, 2, 1), Material(), with_mass=False)
    with pytest.raises(ValueError, match="mass matrix"):
        fem_data(mats)


def test_exudyn_craig_bampton_static_modes_reproduce_K6(small):
    """Exudyn's Hurty–Craig–Bampton RBE2 static modes of the top interface, with the
    bottom interface as the fixed reference, are the plate modes of our condensation:
    their reduced stiffness must equal K6 — up to the sign of the rotations: Exudyn
    1.13's RBE2 rotation modes displace a node at r by r × θ (not θ × r), so
    K_red = S K6 S with S = diag(1, 1, 1, −1, −1, −1)."""
    from exudyn.FEM import HCBstaticModeSelection

    K6 = condense_plate(small).K6
    fem = to_fem_interface(small)
    fem.ComputeHurtyCraigBamptonModes(
        boundaryNodesList=[small.bottom, small.top],
        nEigenModes=2,
        useSparseSolver=True,
        computationMode=HCBstaticModeSelection.RBE2,
    )
    Phi = fem.modeBasis["matrix"][:, :6]
    K_red = Phi.T @ (small.K @ Phi)
    S = np.diag([1.0, 1, 1, -1, -1, -1])
    np.testing.assert_allclose(K_red, S @ K6 @ S, rtol=1e-8, atol=1e-8 * np.abs(K6).max())
