"""The flexible sole's deformed shape: the one computation of its nodes' displacements
and positions (:func:`deformed_nodes`, used by the VTK files, the sole's state access
and the 3-D replay), one VTK unstructured grid per instant, and the ParaView
collection that plays them as a time series."""

from __future__ import annotations

import os

import numpy as np

from cosim.ffrf_sole.kinematics import ep_rotation


def mode_rows(modes, nodes=None) -> np.ndarray:
    """(n, 3, m) rows of the mode basis ``modes.Phi`` for the mesh nodes ``nodes``
    (default: all): node i's displacement in the sole frame is ``rows[i] @ eta``."""
    rows = modes.Phi.reshape(-1, 3, modes.Phi.shape[1])
    return rows if nodes is None else rows[np.asarray(nodes)]


def deformed_nodes(modes, p, R, eta, nodes=None) -> tuple[np.ndarray, np.ndarray]:
    """``(x, u)``: world positions (n, 3) and displacements in the sole frame (n, 3),
    m, of the mesh nodes ``nodes`` (default: all) of the sole with frame origin ``p``,
    rotation ``R`` (sole to world) and modal coordinates ``eta``."""
    X = modes.nodes if nodes is None else modes.nodes[np.asarray(nodes)]
    u = mode_rows(modes, nodes) @ np.asarray(eta, float)
    return np.asarray(p, float) + (X + u) @ np.asarray(R, float).T, u


def write_deformed_mesh(path, modes, q) -> str:
    """Write the sole of mode basis ``modes`` at coordinates q = [p, e, η] to
    ``path`` (.vtu / .vtk via meshio; world coordinates; point data: the
    displacement in the sole frame and in world axes), atomically."""
    import meshio
    from skfem.io.meshio import to_meshio

    from sole_fem.atomic import atomic_path

    q = np.asarray(q, float)
    R = ep_rotation(q[3:7])
    x, u_local = deformed_nodes(modes, q[:3], R, q[7:])
    mm = to_meshio(modes.mesh)
    out = meshio.Mesh(
        points=x, cells=mm.cells, point_data={"displacement_sole_frame": u_local, "displacement_world": u_local @ R.T}
    )
    path = os.fspath(path)
    with atomic_path(path, suffix=os.path.splitext(path)[1] or ".vtu") as tmp:
        meshio.write(tmp, out)
    return path


def write_pvd(path, entries) -> str:
    """Write a ParaView collection ``path`` (.pvd) of ``entries`` = [(time s, file,
    part)] (files relative to the .pvd's folder), atomically: ParaView then plays
    the deformed soles as one time series."""
    from xml.sax.saxutils import quoteattr

    from sole_fem.atomic import write_text

    rows = "\n".join(
        f'    <DataSet timestep="{float(t):.6f}" part="{int(k)}" file={quoteattr(os.fspath(f))}/>'
        for t, f, k in entries
    )
    text = (
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
        f"{rows}\n  </Collection>\n</VTKFile>\n"
    )
    return str(write_text(path, text))
