"""The observer's settings and its per-tick output (``walking_control.observer``, whose
module docstring says what each estimate is and how it is made)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sole_fem.checks import time_step

__all__ = ["ObserverConfig", "Observation"]


@dataclass
class ObserverConfig:
    """Observer settings.

    dt: nominal tick (s), used when the sensor clock does not advance.
    velocity_cutoff_hz: cutoff of the COM-velocity low-pass (Hz).
    velocity_source: "kinematic" (encoders' q̇ + gyro) or "difference" (of the COM).
    contact_fz_min: vertical force below which a foot is not in contact (N).
    sole_thickness: resting foam thickness between sole frame and ground (m).
    sole_deflection: True — an anchor is the foot's *unloaded* rest position and the
        loaded sole frame sits at a_i + R_i δ_i, δ_i = −(K6⁻¹ w_i)[:3] the foam's
        deflection under the measured wrench (needs the sole's K6, ``Observer(...,
        sole_K6=...)``); False — the paper: the sole frame sits at its anchor.
    """

    dt: float = 0.005
    velocity_cutoff_hz: float = 10.0
    velocity_source: str = "kinematic"
    contact_fz_min: float = 10.0
    sole_thickness: float = 0.02
    sole_deflection: bool = True

    def __post_init__(self) -> None:
        time_step(self.dt, "observer.dt")
        if not (math.isfinite(self.velocity_cutoff_hz) and self.velocity_cutoff_hz > 0):
            raise ValueError(
                f"observer.velocity_cutoff_hz must be a positive frequency in Hz, got {self.velocity_cutoff_hz!r}"
            )
        if not self.velocity_cutoff_hz < 0.5 / self.dt:
            raise ValueError(
                f"observer.velocity_cutoff_hz must be below the Nyquist frequency 1/(2 dt) = {0.5 / self.dt:.4g} Hz, "
                f"got {self.velocity_cutoff_hz!r}"
            )
        if self.velocity_source not in ("kinematic", "difference"):
            raise ValueError(
                f"observer.velocity_source must be 'kinematic' or 'difference', got {self.velocity_source!r}"
            )
        if not (math.isfinite(self.contact_fz_min) and self.contact_fz_min > 0):
            raise ValueError(f"observer.contact_fz_min must be a positive force in N, got {self.contact_fz_min!r}")
        if not (math.isfinite(self.sole_thickness) and self.sole_thickness >= 0):
            raise ValueError(f"observer.sole_thickness must be >= 0 m, got {self.sole_thickness!r}")


@dataclass
class Observation:
    """What the observer estimated at one tick (world frame W unless stated; m, m/s, N).

    Per-foot arrays are ordered (right, left). The arrays but ``contact`` are views of
    ``row``, the observer kernels' output row of the tick (``observer_kernels.SLOTS``)
    followed by q; ``comd_raw``, ``p_sole``, ``R_sole`` and ``anchors`` are made from it
    when read.
    """

    t: float
    q: np.ndarray  # (nq,) estimated configuration (anchored floating base)
    com: np.ndarray  # (3,)
    comd: np.ndarray  # (3,) low-passed
    zmp: np.ndarray  # (2,) x, y on the ground plane
    zmp_valid: bool
    fz: np.ndarray  # (2,) vertical force in each sole frame
    contact: np.ndarray  # (2,) bool (read-only)
    mu: np.ndarray  # (2, 6) [F, x_CoP, y_CoP, Γ_z] in each sole frame
    cop_world: np.ndarray  # (2, 2) ground CoP x, y in W
    wrench_sole: np.ndarray  # (2, 6) [f, τ] at each sole-frame origin, sole frame (N, N·m)
    weight_right: float  # anchor weight of the right foot in [0, 1]
    row: np.ndarray  # (ROW + nq,) the tick's row, then q

    @property
    def comd_raw(self) -> np.ndarray:
        """(3,) the COM velocity before the low-pass."""
        return self.row[3:6]

    @property
    def p_sole(self) -> np.ndarray:
        """(2, 3) sole-frame origins in W."""
        return self.row[6:12].reshape(2, 3)

    @property
    def R_sole(self) -> np.ndarray:
        """(2, 3, 3) sole-frame orientations in W."""
        return self.row[54:72].reshape(2, 3, 3)

    @property
    def anchors(self) -> np.ndarray:
        """(2, 3) the sole anchors used this tick (after ``relocate``)."""
        return self.row[15:21].reshape(2, 3)
