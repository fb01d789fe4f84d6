"""Benchmark: a sole of any outline (``softsole stiffness --outline``) — the mesh family
of the example foot (instep and heel cut-out, ``examples/data/foot_right.svg``): nodes,
time to mesh, time to K6, and the convergence criterion per level; then the default
computation with the contact J(μ0).

Plain script (``make bench`` runs it); prints its figures, asserts nothing about time.
"""

from __future__ import annotations

import time
from pathlib import Path

from sole_fem.linear import plate_stiffness
from sole_fem.material import Material
from sole_fem.outline import read_outline
from sole_fem.outline_stiffness import compute_outline_stiffness, level_mesh, outline_hex_mesh, scaled_change

FOOT = Path(__file__).resolve().parent.parent / "examples" / "data" / "foot_right.svg"


def main() -> None:
    outline = read_outline(FOOT)
    H = 0.02
    print(
        f"outline {FOOT.name}: {outline.size[0] * 1e3:.0f} x {outline.size[1] * 1e3:.0f} mm, "
        f"{len(outline.holes)} hole(s), H = {H} m"
    )
    prev = None
    for level in range(2, 7):
        h, nz = level_mesh(level, H)
        t0 = time.perf_counter()
        mesh = outline_hex_mesh(outline, H, h, nz)
        t1 = time.perf_counter()
        K = plate_stiffness(Material(), mesh)
        t2 = time.perf_counter()
        change = "" if prev is None else f", change from level {level - 1}: {100 * scaled_change(prev, K):.2f} %"
        print(
            f"level {level}: h = {h * 1e3:.2f} mm, {nz} layers, {mesh.p.shape[1]} nodes, "
            f"mesh {t1 - t0:.3f} s, K6 {t2 - t1:.3f} s{change}"
        )
        prev = K
    t0 = time.perf_counter()
    res = compute_outline_stiffness(outline, thickness=H)
    print(f"default (level 4) with the contact J(mu0): {time.perf_counter() - t0:.2f} s, {res.n_nodes} nodes")


if __name__ == "__main__":
    main()
