"""cosim.ffrf_sole.output: the ParaView collection of the deformed soles."""


def test_pvd_collection_lists_the_files(tmp_path):
    import xml.etree.ElementTree as ET

    from cosim.ffrf_sole import write_pvd

    p = write_pvd(tmp_path / "s.pvd", [(0.0, "a_000000.vtu", 0), (0.005, "b & c.vtu", 1)])
    sets = ET.parse(p).getroot().find("Collection").findall("DataSet")
    assert [(float(d.get("timestep")), d.get("file"), d.get("part")) for d in sets] == [
        (0.0, "a_000000.vtu", "0"),
        (0.005, "b & c.vtu", "1"),
    ]


def test_deformed_nodes_is_what_the_vtk_file_holds(tmp_path):
    """The one computation of the deformed shape: the VTK file's points and
    displacements are ``deformed_nodes`` of the same coordinates, and a subset of
    nodes gets the same rows."""
    import meshio
    import numpy as np

    from cosim.ffrf_sole import FFRFSoleConfig, build_modes, ep_rotation
    from cosim.ffrf_sole.output import deformed_nodes, write_deformed_mesh

    modes = build_modes(FFRFSoleConfig())
    rng = np.random.default_rng(1)
    e = rng.normal(size=4)
    q = np.concatenate([[0.1, -0.2, 0.3], e / np.linalg.norm(e), 1e-3 * rng.normal(size=modes.n_modes)])
    R = ep_rotation(q[3:7])
    x, u = deformed_nodes(modes, q[:3], R, q[7:])
    assert np.allclose(u, (modes.Phi @ q[7:]).reshape(-1, 3), rtol=0, atol=1e-15)
    assert np.abs(u).max() > 1e-4  # the coordinates deform the sole
    mesh = meshio.read(write_deformed_mesh(tmp_path / "s.vtu", modes, q))
    assert np.allclose(mesh.points, x, rtol=0, atol=1e-12)
    assert np.allclose(mesh.point_data["displacement_sole_frame"], u, rtol=0, atol=1e-12)
    xb, ub = deformed_nodes(modes, q[:3], R, q[7:], modes.bottom)
    assert np.allclose(xb, x[modes.bottom], rtol=0, atol=1e-15)
    assert np.allclose(ub, u[modes.bottom], rtol=0, atol=1e-15)
