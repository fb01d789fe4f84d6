"""Files of the flexible sole's deformed shape: one VTK unstructured grid per
instant, and the ParaView collection that plays them as a time series."""

from __future__ import annotations

import os

import numpy as np

from cosim.ffrf_sole.kinematics import ep_rotation


def write_deformed_mesh(path, modes, q) -> str:
    """Write the sole of mode basis ``modes`` at coordinates q = [p, e, η] to
    ``path`` (.vtu / .vtk via meshio; world coordinates; point data: the
    displacement in the sole frame and in world axes), atomically."""
    import meshio
    from skfem.io.meshio import to_meshio

    from sole_fem.atomic import atomic_path

    q = np.asarray(q, float)
    R = ep_rotation(q[3:7])
    u_local = (modes.Phi @ q[7:]).reshape(-1, 3)
    x = q[:3] + (modes.nodes + u_local) @ R.T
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
