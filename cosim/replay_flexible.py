"""The flexible soles' deformed foam in the replay (``cosim.replay``, ``--sole ffrf`` and
``--sole modal``).

The run log has each flexible sole's modal coordinates η per tick
(``truth.<foot>.sole_modal``, ``cosim.sim_outputs``). The page gets, once, the foam's
boundary surface (the nodes on the six faces of the FEM box mesh, the bottom face's
nodes first, and its triangles) and the rows of the mode basis of those nodes
(``cosim.ffrf_sole.output.mode_rows``, float32), and per frame η of both soles
(float32); it draws node v of a sole at ``X[v] + shape[v] @ η`` in the sole frame
(``cosim/replay_assets/replay_flexible.js``), which is
``cosim.ffrf_sole.output.deformed_nodes``, the computation the ``--vtk-every`` files
use. The colour of each bottom node is the foam's compression there: the node's displacement
towards the top face along the sole's normal (``u_z`` in the sole frame; the top face is
bonded to the foot and does not move in the mode basis), as the bed sole's points show
their spring's compression.

The mode basis is rebuilt from the run's summary (``ffrf_patches``, the perturbation's
``sole_stiffness_scale``) by ``cosim.sim_flexible.flexible_sole_config`` as the run
built it; a basis whose number of modes differs from the log's is refused.

Public API: ``flexible_sole``, ``run_modes``, ``box_surface``, ``MODAL_KEY``.
"""

from __future__ import annotations

import numpy as np

from cosim.replay_page import pack
from sole_fem.gait import SIDES as FEET

__all__ = ["flexible_sole", "run_modes", "box_surface", "MODAL_KEY"]

MODAL_KEY = "truth.{foot}.sole_modal"  # the log's modal coordinates of each flexible sole


def run_modes(summary: dict):
    """The mode basis (``cosim.ffrf_sole.SoleModes``) the run's flexible soles had."""
    from cosim.ffrf_sole import build_modes
    from cosim.sim_flexible import flexible_sole_config

    scale = (summary.get("perturbation") or {}).get("sole_stiffness_scale", 1.0)
    return build_modes(flexible_sole_config(summary.get("ffrf_patches"), float(scale)))


def box_surface(X: np.ndarray, bottom: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The boundary of the structured box mesh with nodes ``X`` (n, 3):
    ``(nodes, bottom_tris, other_tris)``: the node indices of the surface's vertices
    (the ``bottom`` nodes first, in their order), and the triangles (k, 3) of the bottom
    face and of the five others as vertex indices, wound outwards."""
    X = np.asarray(X, float)
    bottom = np.asarray(bottom)
    lo, hi = X.min(axis=0), X.max(axis=0)
    tol = 1e-9 * float(np.max(hi - lo))
    faces = []  # (is the bottom face, triangles as node indices)
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3  # e_b x e_c = e_a
        for sign, value in ((-1, lo[a]), (1, hi[a])):
            ids = np.flatnonzero(np.abs(X[:, a] - value) <= tol)
            ub, ib = np.unique(np.round(X[ids, b] / (1e3 * tol)), return_inverse=True)
            uc, ic = np.unique(np.round(X[ids, c] / (1e3 * tol)), return_inverse=True)
            grid = np.full((len(ub), len(uc)), -1)
            grid[ib, ic] = ids
            if len(ids) != grid.size or (grid < 0).any():
                raise ValueError("box_surface needs a structured box mesh (a full node grid on every face)")
            v00, v10, v11, v01 = grid[:-1, :-1], grid[1:, :-1], grid[1:, 1:], grid[:-1, 1:]
            tris = np.vstack([np.stack(t, axis=-1).reshape(-1, 3) for t in ((v00, v10, v11), (v00, v11, v01))])
            faces.append((a == 2 and sign < 0, tris if sign > 0 else tris[:, ::-1]))
    on_surface = np.unique(np.concatenate([t.ravel() for _, t in faces]))
    nodes = np.concatenate([bottom, np.setdiff1d(on_surface, bottom)])
    local = np.full(len(X), -1)
    local[nodes] = np.arange(len(nodes))
    bot = np.vstack([local[t] for is_bottom, t in faces if is_bottom])
    other = np.vstack([local[t] for is_bottom, t in faces if not is_bottom])
    return nodes, bot, other


def flexible_sole(log: dict, summary: dict, idx: np.ndarray) -> dict | None:
    """The deformed flexible soles at the frames ``idx``: ``{"points": (nb, 3) bottom
    nodes in the sole frame, "compression": (F, 2, nb) m, "surface": the packed surface
    for the page}``; None when the log has no modal coordinates (a run from before they
    were logged)."""
    from cosim.ffrf_sole.output import deformed_nodes, mode_rows

    keys = [MODAL_KEY.format(foot=f) for f in FEET]
    if not all(k in log for k in keys):
        return None
    eta = np.stack([np.asarray(log[k], float)[idx] for k in keys], axis=1)  # (F, 2, m)
    modes = run_modes(summary)
    if modes.n_modes != eta.shape[-1]:
        raise ValueError(
            f"the log has {eta.shape[-1]} modal coordinates per sole; the rebuilt mode basis "
            f"has {modes.n_modes} (the run's sole configuration cannot be rebuilt from its summary)"
        )
    nodes, bot, other = box_surface(modes.nodes, modes.bottom)
    # the bottom nodes' displacement in the sole frame (the pose does not change it)
    u = np.array([[deformed_nodes(modes, np.zeros(3), np.eye(3), q, modes.bottom)[1] for q in row] for row in eta])
    return {
        "points": modes.nodes[modes.bottom],
        "compression": np.maximum(0.0, u[..., 2]),
        "surface": {
            "node_ids": pack(nodes, "i4"),
            "nodes": pack(modes.nodes[nodes]),
            "shape": pack(mode_rows(modes, nodes)),
            "eta": pack(eta),
            "bottom": pack(bot, "i4"),
            "foam": pack(other, "i4"),
            "n_bottom": len(modes.bottom),
        },
    }
