"""Mesh convergence of the plate stiffness K6, and the plot of it.

Mesh family: level k has k hex layers through the thickness and in-plane elements
``aspect`` times as long as they are thick: (nx, ny, nz) = (round(k L / (a H)),
round(k W / (a H)), k). For each level the *significant* entries of K6
(|K_ij| > 1e-6 √(K_ii K_jj)) are compared with the next level; the default mesh is the
first level whose entries all change by less than ``tol`` (1 %) on the next refinement
*and* differ by less than ``tol`` from the finest level studied (the second condition
guards against a slowly converging sequence whose steps are small but add up: the
bonded edges carry a stress singularity, so K6 converges only about linearly in h).

``python -m sole_fem.convergence --out DIR`` runs the study and writes
``DIR/k6_convergence.png`` and ``DIR/k6_convergence.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import save_figure, write_text
from .material import Material

LABELS = ("k_x", "k_y", "k_z", "k_rx", "k_ry", "k_rz")


def family_divisions(level: int, size, aspect: float = 2.0) -> tuple[int, int, int]:
    """(nx, ny, nz) of refinement ``level`` (≥ 1) for a sole of size (L, W, H), m."""
    if int(level) != level or level < 1:
        raise ValueError(f"refinement level must be an integer ≥ 1, got {level!r}")
    if not aspect > 0:
        raise ValueError(f"element aspect ratio must be > 0, got {aspect!r}")
    L, W, H = size
    return (max(1, round(level * L / (aspect * H))), max(1, round(level * W / (aspect * H))), int(level))


def refinement_levels(levels: Iterable[int], progress: bool, desc: str) -> tuple[list[int], Iterable[int]]:
    """``levels`` checked (≥ 2 strictly increasing integers) and the iterable to loop
    over them (a tqdm bar named ``desc`` when ``progress``)."""
    levels = [int(k) for k in levels]
    if len(levels) < 2 or sorted(levels) != levels or len(set(levels)) != len(levels):
        raise ValueError(f"levels must be ≥ 2 strictly increasing integers, got {levels!r}")
    if not progress:
        return levels, levels
    from tqdm import tqdm

    return levels, tqdm(levels, desc=desc, unit="mesh")


def significant(K: np.ndarray, rel: float = 1e-6) -> np.ndarray:
    """Mask of the entries of K that are not round-off (|K_ij| > rel √(K_ii K_jj))."""
    d = np.sqrt(np.abs(np.outer(np.diag(K), np.diag(K))))
    return np.abs(K) > rel * d


def max_relative_change(K_coarse: np.ndarray, K_fine: np.ndarray) -> float:
    """Largest |ΔK_ij| / |K_ij| over the significant entries of the finer K6."""
    mask = significant(K_fine)
    return float(np.max(np.abs(K_coarse - K_fine)[mask] / np.abs(K_fine)[mask]))


@dataclass
class ConvergenceStudy:
    """levels, divisions, nodes, K6 list, wall times (s), max relative change to the
    next level and to the finest level, and the chosen level (None if none)."""

    levels: list
    divisions: list
    nodes: list
    K6: list
    wall_time_s: list
    change_to_next: list
    change_to_finest: list
    tol: float
    chosen: int | None

    def to_dict(self) -> dict:
        return {
            "levels": self.levels,
            "divisions": [list(d) for d in self.divisions],
            "nodes": self.nodes,
            "K6_diagonal": [np.diag(k).tolist() for k in self.K6],
            "wall_time_s": self.wall_time_s,
            "change_to_next": self.change_to_next,
            "change_to_finest": self.change_to_finest,
            "tol": self.tol,
            "chosen_level": self.chosen,
            "chosen_divisions": list(self.divisions[self.levels.index(self.chosen)]) if self.chosen else None,
        }


def run_study(
    material: Material | None = None,
    size: tuple[float, float, float] = (0.224, 0.13, 0.02),
    levels: Iterable[int] = range(1, 6),
    aspect: float = 2.0,
    tol: float = 0.01,
    progress: bool = False,
) -> ConvergenceStudy:
    """K6 on each level of the mesh family (see module docstring)."""
    from .linear import plate_stiffness
    from .mesh import box_mesh

    material = material or Material()
    levels, it = refinement_levels(levels, progress, "K6 convergence")
    divs, nodes, Ks, times = [], [], [], []
    for k in it:
        d = family_divisions(k, size, aspect)
        t0 = time.perf_counter()
        Ks.append(plate_stiffness(material, box_mesh(*size, *d)))
        times.append(time.perf_counter() - t0)
        divs.append(d)
        nodes.append((d[0] + 1) * (d[1] + 1) * (d[2] + 1))
    changes = [max_relative_change(Ks[i], Ks[i + 1]) for i in range(len(Ks) - 1)]
    to_finest = [max_relative_change(K, Ks[-1]) for K in Ks]
    chosen = next((levels[i] for i, c in enumerate(changes) if c < tol and to_finest[i] < tol), None)
    return ConvergenceStudy(levels, divs, nodes, Ks, times, changes, to_finest, tol, chosen)


def plot_study(study: ConvergenceStudy, path) -> Path:
    """Two panels: K6 diagonal relative to the finest mesh, and the change to the next
    level against the node count. Written atomically as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Kf = study.K6[-1]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for i, lab in enumerate(LABELS):
        a1.semilogx(study.nodes, [k[i, i] / Kf[i, i] for k in study.K6], "o-", label=lab)
    a1.set_xlabel("nodes")
    a1.set_ylabel("K6 diagonal / finest mesh")
    a1.set_title("K6 diagonal (top-face centre)")
    a1.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=8)
    a2.loglog(study.nodes[:-1], [100 * c for c in study.change_to_next], "s-", label="to next level")
    a2.loglog(study.nodes[:-1], [100 * c for c in study.change_to_finest[:-1]], "^-", label="to finest level")
    a2.axhline(100 * study.tol, color="r", ls="--", label=f"{100 * study.tol:g} % criterion")
    if study.chosen is not None:
        i = study.levels.index(study.chosen)
        a2.plot(
            study.nodes[i], 100 * study.change_to_next[i], "r*", ms=14, label=f"default {tuple(study.divisions[i])}"
        )
    a2.set_xlabel("nodes")
    a2.set_ylabel("max relative change, %")
    a2.set_title("significant 6×6 entries")
    a2.grid(True, which="both", alpha=0.3)
    a2.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sole_fem.convergence", description="K6 mesh convergence study (writes a PNG and a JSON)"
    )
    parser.add_argument("--out", default="out/sole_fem", help="output directory")
    parser.add_argument("--max-level", type=int, default=6, help="finest refinement level (≥ 2)")
    args = parser.parse_args(argv)
    study = run_study(levels=range(1, args.max_level + 1), progress=True)
    out = Path(args.out)
    png = plot_study(study, out / "k6_convergence.png")
    write_text(out / "k6_convergence.json", json.dumps(study.to_dict(), indent=2))
    for k, d, n, c, f, t in zip(
        study.levels,
        study.divisions,
        study.nodes,
        study.change_to_next + [None],
        study.change_to_finest,
        study.wall_time_s,
    ):
        print(
            f"level {k}: mesh {d}, {n} nodes, {t:.2f} s, change to next: "
            + ("-" if c is None else f"{100 * c:.2f} %")
            + f", to finest: {100 * f:.2f} %"
        )
    print(f"chosen level {study.chosen}; wrote {png}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
