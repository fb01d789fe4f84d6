"""A grid-of-contacts sole calibrated to the FEM plate stiffness K6 (numpy only).

The co-simulation replaces the foam by n_x × n_y contact points under the foot, each
a normal spring-damper (k_n, d_n) and an isotropic tangential spring-damper
(k_t, d_t). Points sit at the centres of an n_x × n_y grid of cells covering the
L × W footprint, at the foam bottom z = −H, in the sole frame (origin at the centre of
the top face, x forward, z up).

Grid stiffness at the sole-frame origin, for springs diag(k_t, k_t, k_n) at r_i:
K_grid = Σ T_iᵀ diag(k_t, k_t, k_n) T_i with u_i = t + θ × r_i, so

    K_xx = K_yy = Σ k_t,          K_zz = Σ k_n,
    K_rxrx = Σ k_n y² + H² Σ k_t, K_ryry = Σ k_n x² + H² Σ k_t,
    K_rzrz = Σ k_t (x² + y²).

Calibration (``docs/cosim.md`` — vertical springs carry roll and pitch, tangential springs
shear and yaw): uniform weights cannot match the FEM exactly (the FEM's bonded edges
are softer than a uniform spring bed: K_ry(FEM) ≈ 0.98 k_z I_yy / A), so each family
gets a quadratic weight profile,

    k_t,i = α + β (x_i² + y_i²),      k_n,i = a + b x_i² + c y_i²,

solved from the linear equations Σk_t = (K_xx + K_yy)/2, Σ k_t r² = K_rzrz, and
Σ k_n = K_zz, Σ k_n x² = K_ryry − H² Σ k_t, Σ k_n y² = K_rxrx − H² Σ k_t. When each point
stands for a patch whose contact is integrated over its area (``cosim.point_contact``,
``cosim.patch_quadrature``: sub-points at offsets o within the patch), a bed in full
contact gains the patch's own second moments σ_x² = Σ w o_x², σ_y² = Σ w o_y² in roll
and pitch; ``patch_moments = (σ_x², σ_y²)`` puts them in the moment equations,
Σ k_n (x² + σ_x²) = K_ryry − H² Σ k_t and Σ k_n (y² + σ_y²) = K_rxrx − H² Σ k_t. The z,
roll, pitch and yaw diagonals then match exactly; x and y each miss by half their relative
difference (isotropic tangential springs), ≈ 0.7 % for the default sole. A weight
≤ 0 (possible on a very coarse grid) raises ``ValueError``.

Damping: stiffness-proportional (Kelvin–Voigt with one time constant τ for every
spring, d = τ k), τ = 2 ζ / ω_ref, with ω_ref = √(K_zz / m_ref) the vertical natural
frequency of the nominal load m_ref = F_z0 / g on one sole. Every grid mode of
frequency ω then has damping ratio ζ ω / ω_ref, and the nominal vertical mode exactly
ζ. Default ζ = 0.1: closed-cell polymer foams have loss factors η ≈ 0.1–0.3, and
ζ ≈ η / 2 at resonance.

Viscoelastic branch: a viscous damper alone has the loss factor η(ω) = τ ω, so
with τ set at the vertical mode (~178 rad/s) the robot's slow sole-rocking modes
(~5–20 rad/s: body roll on one sole, rocking between the two feet) see η ≈ 0.006–0.02,
ten times less than a foam dissipates there (a foam's loss factor is roughly
independent of frequency). Each normal spring therefore also gets a Maxwell branch in
parallel (standard linear solid): a spring k_m = β k_n in series with a damper of
relaxation time τ_m. Static stiffness stays k_n (the FEM's K6; the branch relaxes),
the dynamic stiffness rises to (1 + β) k_n well above 1/τ_m, and the loss factor of
the normal springs is (:func:`loss_factor`)

    η(ω) = [β ωτ_m / (1 + ω²τ_m²) + τ ω] / [1 + β ω²τ_m² / (1 + ω²τ_m²)].

Defaults β = 0.5, τ_m = 0.1 s (branch centred on 10 rad/s, the middle of the
rocking band): η ≈ 0.19 at 5 rad/s, 0.21 at 10, 0.16 at 20, 0.15 at the vertical mode.
These are estimates chosen to give η ≈ 0.1–0.3 across the robot's band, the range
quoted above for polymer foams — not a measurement of this foam. The tangential
springs keep the viscous damper only (the rocking modes load the normal springs).
``maxwell_ratio = 0`` removes the branch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .model import GRAVITY, SoleModel

#: Default grid: 12 × 7 points, pitch 18.7 mm × 18.6 mm on the default sole
#: (the gravel stones are 10–20 mm).
DEFAULT_GRID = (12, 7)
DEFAULT_DAMPING_RATIO = 0.1
DEFAULT_MAXWELL_RATIO = 0.5  # β = k_m / k_n
DEFAULT_MAXWELL_TIME = 0.1  # s, τ_m


def loss_factor(omega, tau: float, maxwell_ratio: float, maxwell_time: float):
    """Loss factor η(ω) (dimensionless) of one normal spring k_n with its viscous
    damper τ k_n and its Maxwell branch (β k_n, τ_m), at angular frequency ω [rad/s]
    (see module docstring): η = k''(ω) / k'(ω)."""
    w = np.asarray(omega, dtype=float)
    x = w * maxwell_time
    storage = 1.0 + maxwell_ratio * x * x / (1.0 + x * x)
    loss = maxwell_ratio * x / (1.0 + x * x) + tau * w
    return loss / storage


def grid_points(length: float, width: float, thickness: float, nx: int, ny: int) -> np.ndarray:
    """(nx·ny, 3) cell-centre points of the footprint at z = −thickness, m (x fastest)."""
    xs = -length / 2 + (np.arange(nx) + 0.5) * length / nx
    ys = -width / 2 + (np.arange(ny) + 0.5) * width / ny
    X, Y = np.meshgrid(xs, ys)
    return np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, -thickness)])


def grid_stiffness6(points, k_n, k_t, ref=(0.0, 0.0, 0.0)) -> np.ndarray:
    """6×6 stiffness (SI, order x, y, z, rx, ry, rz) at ``ref`` of bonded point springs:
    normal (z) stiffness k_n and isotropic tangential stiffness k_t at ``points`` (m)."""
    r = np.asarray(points, float) - np.asarray(ref, float)
    kn = np.broadcast_to(np.asarray(k_n, float), (len(r),))
    kt = np.broadcast_to(np.asarray(k_t, float), (len(r),))
    K = np.zeros((6, 6))
    for ri, kni, kti in zip(r, kn, kt):
        x, y, z = ri
        # rows of T_i: u = t + θ × r
        T = np.array([[1, 0, 0, 0, z, -y], [0, 1, 0, -z, 0, x], [0, 0, 1, y, -x, 0]], float)
        K += T.T @ np.diag([kti, kti, kni]) @ T
    return K


@dataclass
class GridSole:
    """A calibrated grid-of-contacts sole (sole frame, SI units).

    Attributes:
        points: (n, 3) contact points, m (z = −thickness), x-index fastest.
        k_n, k_t: (n,) normal / tangential spring stiffness, N/m.
        d_n, d_t: (n,) normal / tangential damping, N·s/m.
        nx, ny: grid size; pitch: (dx, dy) spacing, m.
        K6_target: the FEM K6 it was calibrated to; tau: damping time constant, s;
        damping_ratio: ζ of the nominal vertical mode.
        k_m: (n,) Maxwell-branch stiffness of the normal springs, N/m (β k_n);
        tau_m: its relaxation time, s.
        patch_moments: (σ_x², σ_y²) m², the second moments of area per unit area of
            the patch each point stands for (0, 0: point contacts).
    """

    points: np.ndarray
    k_n: np.ndarray
    k_t: np.ndarray
    d_n: np.ndarray
    d_t: np.ndarray
    nx: int
    ny: int
    pitch: tuple
    K6_target: np.ndarray
    tau: float
    damping_ratio: float
    k_m: np.ndarray = None  # type: ignore[assignment]  # None: zeros, set in __post_init__
    tau_m: float = DEFAULT_MAXWELL_TIME
    patch_moments: tuple = (0.0, 0.0)

    def __post_init__(self):
        if self.k_m is None:
            self.k_m = np.zeros_like(np.asarray(self.k_n, dtype=float))

    def loss_factor(self, omega):
        """Loss factor η(ω) of the normal springs (all share it), ω in rad/s."""
        ratio = float(self.k_m[0] / self.k_n[0]) if len(self.k_n) else 0.0
        return loss_factor(omega, self.tau, ratio, self.tau_m)

    def stiffness6(self) -> np.ndarray:
        """The grid's own 6×6 stiffness at the sole-frame origin (patches in full
        contact with flat ground: their second moments add to roll and pitch)."""
        K = grid_stiffness6(self.points, self.k_n, self.k_t)
        K[3, 3] += self.k_n.sum() * self.patch_moments[1]
        K[4, 4] += self.k_n.sum() * self.patch_moments[0]
        return K

    def damping6(self) -> np.ndarray:
        """The grid's 6×6 damping at the sole-frame origin, N·s/m etc."""
        return grid_stiffness6(self.points, self.d_n, self.d_t)

    def diagonal_errors(self) -> np.ndarray:
        """Relative errors of the grid's 6×6 diagonal against the FEM K6."""
        return np.diag(self.stiffness6()) / np.diag(self.K6_target) - 1.0

    def to_dict(self) -> dict:
        return {
            "points": self.points.tolist(),
            "k_n": self.k_n.tolist(),
            "k_t": self.k_t.tolist(),
            "d_n": self.d_n.tolist(),
            "d_t": self.d_t.tolist(),
            "nx": self.nx,
            "ny": self.ny,
            "pitch": list(self.pitch),
            "K6_target": self.K6_target.tolist(),
            "tau": self.tau,
            "damping_ratio": self.damping_ratio,
            "k_m": self.k_m.tolist(),
            "tau_m": self.tau_m,
            "patch_moments": list(self.patch_moments),
        }


def grid_count(name, n) -> int:
    """``n`` as a grid size (an integer ≥ 3), or ``ValueError`` naming ``name``."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 3:
        raise ValueError(
            f"grid size {name} must be an integer ≥ 3 (the quadratic weight profile needs "
            f"three distinct coordinates), got {n!r}"
        )
    return int(n)


def calibrate_grid(
    sole,
    nx: int = DEFAULT_GRID[0],
    ny: int = DEFAULT_GRID[1],
    *,
    length: float | None = None,
    width: float | None = None,
    thickness: float | None = None,
    damping_ratio: float = DEFAULT_DAMPING_RATIO,
    reference_mass: float | None = None,
    maxwell_ratio: float = DEFAULT_MAXWELL_RATIO,
    maxwell_time: float = DEFAULT_MAXWELL_TIME,
    patch_moments=(0.0, 0.0),
) -> GridSole:
    """Calibrate an nx × ny grid of contacts to a sole's K6.

    Args:
        sole: a :class:`SoleModel` (dimensions and F_z0 taken from it) or a 6×6 K6
            (then ``length``, ``width``, ``thickness`` in m are required).
        nx, ny: grid points along x (length) and y (width), ≥ 3 each.
        damping_ratio: ζ of the nominal vertical mode (0 ≤ ζ < 1).
        reference_mass: kg, mass on one sole for the damping time constant (default
            F_z0 / g of the sole model, or 39 kg / 2 with a raw K6).
        maxwell_ratio: β ≥ 0, the normal springs' Maxwell branch stiffness k_m = β k_n
            (0: no branch); maxwell_time: its relaxation time τ_m > 0, s.
        patch_moments: (σ_x², σ_y²) ≥ 0 in m², the second moments of area per unit
            area of the patch each point's contact is integrated over (see the module
            docstring; ``cosim.patch_quadrature.PatchRule.second_moments``).
    """
    nx, ny = grid_count("nx", nx), grid_count("ny", ny)
    if isinstance(sole, SoleModel):
        K6 = sole.K6
        L, W, H = sole.length, sole.width, sole.thickness
        m_ref = reference_mass if reference_mass is not None else sole.fz0 / GRAVITY
    else:
        K6 = np.array(sole, dtype=float)
        if K6.shape != (6, 6) or not np.all(np.isfinite(K6)):
            raise ValueError("sole must be a SoleModel or a finite 6×6 K6 array")
        if length is None or width is None or thickness is None:
            raise ValueError("with a raw K6, give length, width and thickness (m)")
        L, W, H = float(length), float(width), float(thickness)
        m_ref = reference_mass if reference_mass is not None else 39.0 / 2
    for name, v in (("length", L), ("width", W), ("thickness", H), ("reference_mass", m_ref)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    if np.any(np.diag(K6) <= 0):
        raise ValueError("K6 must have a positive diagonal")
    if not (0.0 <= damping_ratio < 1.0):
        raise ValueError(f"damping_ratio must be in [0, 1), got {damping_ratio!r}")
    if not (math.isfinite(maxwell_ratio) and maxwell_ratio >= 0.0):
        raise ValueError(f"maxwell_ratio must be a finite number >= 0, got {maxwell_ratio!r}")
    if not (math.isfinite(maxwell_time) and maxwell_time > 0.0):
        raise ValueError(f"maxwell_time must be a positive time in s, got {maxwell_time!r}")

    try:
        sx2, sy2 = (float(v) for v in patch_moments)
    except (TypeError, ValueError):
        raise ValueError(f"patch_moments must be two second moments >= 0 (m²), got {patch_moments!r}") from None
    if not (math.isfinite(sx2) and math.isfinite(sy2) and sx2 >= 0 and sy2 >= 0):
        raise ValueError(f"patch_moments must be two second moments >= 0 (m²), got {patch_moments!r}")

    P = grid_points(L, W, H, nx, ny)
    x2, y2 = P[:, 0] ** 2, P[:, 1] ** 2
    n = len(P)
    # tangential: k_t = α + β r²
    kt_sum = 0.5 * (K6[0, 0] + K6[1, 1])
    r2 = x2 + y2
    A_t = np.array([[n, r2.sum()], [r2.sum(), (r2 * r2).sum()]])
    alpha, beta = np.linalg.solve(A_t, [kt_sum, K6[5, 5]])
    k_t = alpha + beta * r2
    # normal: k_n = a + b x² + c y²
    rhs = np.array([K6[2, 2], K6[4, 4] - H * H * kt_sum, K6[3, 3] - H * H * kt_sum])
    basis = np.column_stack([np.ones(n), x2, y2])
    moments = np.vstack([np.ones(n), x2 + sx2, y2 + sy2])
    coef = np.linalg.solve(moments @ basis, rhs)
    k_n = basis @ coef
    if np.any(k_n <= 0) or np.any(k_t <= 0):
        raise ValueError(
            f"the {nx}×{ny} grid cannot match K6 with positive springs "
            f"(min k_n = {k_n.min():.4g}, min k_t = {k_t.min():.4g} N/m); use a finer grid"
        )
    omega_ref = math.sqrt(K6[2, 2] / m_ref)
    tau = 2.0 * damping_ratio / omega_ref
    return GridSole(
        points=P,
        k_n=k_n,
        k_t=k_t,
        d_n=tau * k_n,
        d_t=tau * k_t,
        nx=nx,
        ny=ny,
        pitch=(L / nx, W / ny),
        K6_target=np.array(K6),
        tau=tau,
        damping_ratio=float(damping_ratio),
        k_m=float(maxwell_ratio) * k_n,
        tau_m=float(maxwell_time),
        patch_moments=(sx2, sy2),
    )
