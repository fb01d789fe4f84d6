"""The foam of the sole: an isotropic elastic material.

Defaults are the paper's foam (Pajon et al. 2017, §VI): Young's modulus
E = 0.32 MPa, Poisson's ratio ν = 0.31. The paper gives no density; we use
200 kg/m³, typical of the closed-cell EVA / polyurethane foams used for shoe soles
(they range 100–300 kg/m³). The density only enters mass matrices (dynamics),
never the static stiffness.

Two constitutive models share these parameters:

- ``"linear"``: small-strain isotropic linear elasticity,
  σ = λ tr(ε) I + 2 μ ε;
- ``"neo_hookean"``: compressible neo-Hookean (large deformation), with the same
  small-strain limit (shear modulus μ, Lamé λ). Solved by ``sole_fem`` part 2.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

MODELS = ("linear", "neo_hookean")


@dataclass(frozen=True)
class Material:
    """Isotropic elastic foam.

    Attributes:
        E: Young's modulus, Pa (> 0).
        nu: Poisson's ratio, dimensionless, in the open interval (−1, 0.5).
        density: mass density, kg/m³ (> 0).
        model: constitutive model, ``"linear"`` or ``"neo_hookean"``.
    """

    E: float = 0.32e6
    nu: float = 0.31
    density: float = 200.0
    model: str = "linear"

    def __post_init__(self) -> None:
        for name in ("E", "nu", "density"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"material {name} must be a real number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"material {name} must be finite, got {value!r}")
        if self.E <= 0:
            raise ValueError(f"Young's modulus E must be > 0 Pa, got {self.E!r}")
        if not (-1.0 < self.nu < 0.5):
            raise ValueError(f"Poisson's ratio nu must lie in the open interval (-1, 0.5), got {self.nu!r}")
        if self.density <= 0:
            raise ValueError(f"density must be > 0 kg/m^3, got {self.density!r}")
        if self.model not in MODELS:
            raise ValueError(f"material model must be one of {MODELS}, got {self.model!r}")

    @property
    def lame_lambda(self) -> float:
        """First Lamé parameter λ = E ν / ((1 + ν)(1 − 2ν)), Pa."""
        return self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))

    @property
    def lame_mu(self) -> float:
        """Shear modulus μ = G = E / (2 (1 + ν)), Pa."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def shear_modulus(self) -> float:
        """Shear modulus G, Pa (same as :attr:`lame_mu`)."""
        return self.lame_mu

    @property
    def bulk_modulus(self) -> float:
        """Bulk modulus K = E / (3 (1 − 2ν)), Pa."""
        return self.E / (3.0 * (1.0 - 2.0 * self.nu))

    @property
    def p_wave_modulus(self) -> float:
        """Constrained (oedometric) modulus λ + 2μ, Pa: the stiffness of a laterally
        confined layer in compression."""
        return self.lame_lambda + 2.0 * self.lame_mu

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Material:
        allowed = {"E", "nu", "density", "model"}
        unknown = set(data) - allowed
        if unknown:
            raise ValueError(f"unknown material keys {sorted(unknown)}; allowed: {sorted(allowed)}")
        return cls(**data)
