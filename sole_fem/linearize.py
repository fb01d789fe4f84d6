"""J(μ0) = ∂μ/∂δ of the preloaded, contacting sole (paper §V; ``docs/sole_model.md``).

Coordinates (see :mod:`sole_fem.contact`):

- δ = [p, θ] (m, rad): pose of the foot's sole frame (the top-face centre) relative to
  its unloaded resting pose on the ground, θ a rotation vector (small).
- w = [F, τ]: wrench the sole exerts on the foot, moment τ at the foot's sole-frame
  origin, components in the foot's (sole-frame) axes: what the ankle F/T sensor
  measures, moved to the sole frame.
- μ = [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z]: x_CoP = −τ_y/F_z, y_CoP = τ_x/F_z, the CoP in
  the plane z = 0 of the foot's sole frame (the top face), relative to its centre; Γ_z
  the vertical moment at the CoP.

Nominal state μ0 = [0, 0, F_z0, 0, 0, 0], F_z0 = M g / 2 (M = 39 kg).  The tangent is
the Schur-complement plate stiffness of the FEM at the converged nominal contact state
(contact set fixed: every node in contact at μ0 carries a compressive reaction, so small
motions do not change it), plus the geometric terms of expressing the wrench in the
moving foot frame:

    ∂w/∂δ = −K6_t + [[0, [F]×], [0, [τ]×]],      J = ∂μ/∂w (w0) · ∂w/∂δ

:func:`finite_difference_J` recomputes J by central differences of full nonlinear
contact solves (displacement driven) — the check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .contact import ContactResult, SoleContact, plate_tangent, skew
from .model import FZ0_DEFAULT, dmu_dwrench, mu_of_wrench

__all__ = ["Linearization", "linearize", "finite_difference_J", "fit_fz_law"]


@dataclass
class Linearization:
    """J (∂μ/∂δ), J_wrench (∂w/∂δ), the plate tangent K6_t (∂(−w_world)/∂δ), the
    nominal deformation ``delta0`` and wrench ``wrench0`` at μ0, and the contact state."""

    J: np.ndarray
    J_wrench: np.ndarray
    K6_t: np.ndarray
    delta0: np.ndarray
    mu0: np.ndarray
    wrench0: np.ndarray
    state: ContactResult


def wrench_jacobian(sc: SoleContact, res: ContactResult, S=None) -> np.ndarray:
    """∂w/∂δ (foot axes, moment at the foot's sole-frame origin) at ``res``
    (``S``: its :func:`sole_fem.contact.plate_tangent`, if already computed)."""
    S = plate_tangent(sc, res) if S is None else S
    w = res.wrench
    D = -S.copy()
    D[0:3, 3:6] += skew(w[:3])
    D[3:6, 3:6] += skew(w[3:])
    return D


def linearize(sc: SoleContact, fz0: float = FZ0_DEFAULT, mu0=None) -> Linearization:
    """J(μ0) of the sole ``sc`` at μ0 (default [0, 0, fz0, 0, 0, 0]; N, m)."""
    mu0 = np.array([0.0, 0.0, fz0, 0.0, 0.0, 0.0]) if mu0 is None else np.asarray(mu0, float)
    if mu0.shape != (6,) or not mu0[2] > 0:
        raise ValueError("mu0 must be 6 numbers with F_z > 0")
    res = sc.solve(mu=mu0)
    S = plate_tangent(sc, res)
    Jw = wrench_jacobian(sc, res, S)
    J = dmu_dwrench(res.wrench) @ Jw
    return Linearization(
        J=J,
        J_wrench=Jw,
        K6_t=S,
        delta0=res.delta.copy(),
        mu0=mu_of_wrench(res.wrench),
        wrench0=res.wrench.copy(),
        state=res,
    )


def finite_difference_J(sc: SoleContact, delta0, h=(2e-6, 2e-6, 2e-6, 2e-5, 2e-5, 2e-5)):
    """(J_fd, Jw_fd): central differences of μ(δ) and w(δ) by displacement-driven
    nonlinear contact solves at δ0 ± h_i e_i (m, rad)."""
    delta0 = np.asarray(delta0, float)
    J = np.zeros((6, 6))
    Jw = np.zeros((6, 6))
    for i in range(6):
        e = np.zeros(6)
        e[i] = h[i]
        rp = sc.solve(delta=delta0 + e)
        rm = sc.solve(delta=delta0 - e)
        J[:, i] = (rp.mu - rm.mu) / (2 * h[i])
        Jw[:, i] = (rp.wrench - rm.wrench) / (2 * h[i])
    return J, Jw


def rotational_stiffness(sc: SoleContact, fz: float, cop=(0.0, 0.0)):
    """(∂x_CoP/∂θ_y, ∂y_CoP/∂θ_x, ∂τ_y/∂θ_y, ∂τ_x/∂θ_x) at F_z = ``fz`` (N) and the
    given CoP (m), from the tangent at that preloaded state."""
    res = sc.solve(mu=[0.0, 0.0, fz, cop[0], cop[1], 0.0])
    Jw = wrench_jacobian(sc, res)
    J = dmu_dwrench(res.wrench) @ Jw
    return J[3, 4], J[4, 3], Jw[4, 4], Jw[3, 3]


def fit_fz_law(sc: SoleContact, fz0: float = FZ0_DEFAULT, ratios=(0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0)):
    """The rotational-stiffness factor k_f(F_z) of this sole, measured by the FEM: the
    mean over roll and pitch of ∂CoP/∂θ at F_z relative to its value at F_z0 (the
    factor by which ``SoleModel.J_at`` scales the rotation columns of J).  Returns the
    ``{"kind": "loglog_table", ...}`` law of :class:`sole_fem.model.SoleModel` (read as
    a piecewise power law: k_f ≈ F_z0/F_z on flat ground, which interpolation linear in
    F_z misses by up to 12 % between the default nodes) plus the raw numbers."""
    ratios = np.asarray(ratios, float)
    if np.any(ratios <= 0) or np.any(np.diff(ratios) <= 0) or not np.any(np.isclose(ratios, 1.0)):
        raise ValueError("ratios must be positive, increasing and contain 1.0")
    rows = [rotational_stiffness(sc, r * fz0) for r in ratios]
    a = np.array(rows)
    i0 = int(np.argmin(abs(ratios - 1.0)))
    kf = 0.5 * (a[:, 0] / a[i0, 0] + a[:, 1] / a[i0, 1])
    law = {
        "kind": "loglog_table",
        "fz_over_fz0": ratios.tolist(),
        "kf": kf.tolist(),
        "source": "sole_fem.linearize.fit_fz_law: mean over roll/pitch of dCoP/dtheta(F_z) / "
        "dCoP/dtheta(F_z0), nonlinear contact FEM on flat ground; interpolated "
        "log-log (held-out error in tests/test_linearize.py)",
    }
    return law, a
