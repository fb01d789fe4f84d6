"""Parameters of the flexible sole (both kinds: ``ffrf`` and ``modal``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

GRAVITY = 9.81


@dataclass
class FFRFSoleConfig:
    """Parameters of the flexible sole (SI units), shared by the exact FFRF body
    (:class:`cosim.ffrf_sole.body.FFRFSole`) and the modal sole
    (:class:`cosim.ffrf_sole.modal.ModalSole`).

    Attributes:
        length, width, thickness: foam block, m (defaults: the paper's HRP-4 sole).
        mesh: (nx, ny, nz) hex divisions of :func:`sole_fem.mesh.box_mesh`.
        patches: (px, py) bottom patches = contact points; pitch L/px, W/py must be
            ≤ ``max_pitch`` (default 0.02 m, no coarser than the stones).
        n_eig: number of fixed-top (HCB interface) normal modes.
        E, nu, density: foam (Pa, -, kg/m³); defaults from ``sole_fem.material``.
        penalty: normal contact stiffness factor c_n: k_n = c_n E/H per unit area.
        tangential_penalty: same for the tangential stick spring.
        contact_damping: normal contact damping per unit area and per unit
            penalty-stiffness, s (d_n = contact_damping · k_n).
        friction: Coulomb coefficient μ.
        stiffness_damping: stiffness-proportional (Rayleigh) damping of the modal
            coordinates, s.
        max_pitch: largest allowed patch pitch, m.
        subsamples: (nx, ny) sub-points per patch: each patch's contact is the
            integral of its penetration over its area, by the midpoint rule of
            ``cosim.patch_quadrature`` (default 12 × 12, 1.6 mm apart at 12 × 7
            patches; the stones are 10–20 mm). On ten stone beds at the nominal load
            its force, CoP and moment are within 0.86 % / 0.59 mm / 0.42 % of 24 × 24
            (``cosim.ffrf_sole.gravel_convergence``,
            ``data/results/ffrf_gravel_convergence``; 1.5 % / 1.0 mm / 1.0 % on the
            terrain's former 1 mm grid, ``data/results/ffrf_gravel_subsamples_12x12``);
            8 × 8 missed 2 % / 1 mm in 5 of 39 cases there (up to 2.5 % / 1.7 mm of
            16 × 16, ``data/results/ffrf_gravel_subsamples_8x8``);
            (1, 1) samples the patch point only.
    """

    length: float = 0.224
    width: float = 0.13
    thickness: float = 0.02
    mesh: tuple = (23, 13, 4)
    patches: tuple = (12, 7)
    n_eig: int = 6
    E: float = 0.32e6
    nu: float = 0.31
    density: float = 200.0
    penalty: float = 100.0
    tangential_penalty: float = 100.0
    contact_damping: float = 2e-3
    friction: float = 0.8
    stiffness_damping: float = 2e-3
    max_pitch: float = 0.02
    subsamples: tuple = (12, 12)

    def __post_init__(self):
        for name in ("length", "width", "thickness", "E", "density", "penalty", "tangential_penalty", "max_pitch"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"FFRF sole {name} must be a positive finite number, got {v!r}")
        for name in ("contact_damping", "friction", "stiffness_damping"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"FFRF sole {name} must be a finite number ≥ 0, got {v!r}")
        if not (-1.0 < self.nu < 0.5):
            raise ValueError(f"Poisson's ratio nu must be in (-1, 0.5), got {self.nu!r}")
        for name, n in (("mesh", 3), ("patches", 2), ("subsamples", 2)):
            v = tuple(getattr(self, name))
            if len(v) != n or not all(
                isinstance(k, (int, np.integer)) and not isinstance(k, bool) and k >= 1 for k in v
            ):
                raise ValueError(f"FFRF sole {name} must be {n} integers ≥ 1, got {v!r}")
            setattr(self, name, tuple(int(k) for k in v))
        if isinstance(self.n_eig, bool) or not isinstance(self.n_eig, (int, np.integer)) or self.n_eig < 0:
            raise ValueError(f"n_eig must be an integer ≥ 0, got {self.n_eig!r}")
        px, py = self.patches
        nx, ny, _ = self.mesh
        if px > nx + 1 or py > ny + 1:
            raise ValueError(f"patches {self.patches} finer than the bottom nodes of mesh {self.mesh}")
        pitch = (self.length / px, self.width / py)
        if max(pitch) > self.max_pitch * (1 + 1e-9):
            raise ValueError(
                f"patch pitch {pitch[0] * 1e3:.1f} x {pitch[1] * 1e3:.1f} mm is coarser than "
                f"max_pitch = {self.max_pitch * 1e3:.1f} mm: use more patches"
            )

    @property
    def material(self):
        from sole_fem.material import Material

        return Material(E=float(self.E), nu=float(self.nu), density=float(self.density))
