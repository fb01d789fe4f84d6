"""Pole placement of the ZMP-COM tracker (paper §III, ``docs/controller.md`` §2).

One horizontal axis of the linear inverted pendulum with a lagging ZMP,
state x = [x_c, ẋ_c, x_z] (m, m/s, m), the integral state v̇ = x_c − x^d_c (m·s):

    ẋ = A x + B x^c_z,   A = [[0, 1, 0], [ω², 0, −ω²], [0, 0, −1/T_p]],  B = [0, 0, 1/T_p]ᵀ
    x^c_z = K_l x^d − K_r x − k_i v,     K_l = K_r + [0, 0, 1]

``pole_placement_gains`` gives (K_r, k_i) in closed form so that the augmented closed
loop Ā − B̄ [K_r, k_i] has the requested poles (the paper: (−4, −4, −3, −ω),
T_p = 0.11 s). ``discrete_closed_loop`` is the exact zero-order-hold closed loop of
the 200 Hz controller (rectangle-rule integral), and ``discrete_pole_placement_gains``
places its sampled poles exactly at exp(λ_j dt) instead.

Public API
----------
- ``state_matrices(omega, tp) -> (A, B)``, ``augmented_matrices(omega, tp) -> (Ā, B̄)``
- ``pole_placement_gains(poles, omega, tp) -> (k_r (3,), k_i)``
- ``static_gain(k_r) -> K_l (3,)``
- ``characteristic_polynomial(k_r, k_i, omega, tp) -> (5,)`` coefficients (λ⁴ … λ⁰)
- ``closed_loop_matrix(k_r, k_i, omega, tp) -> (4, 4)``
- ``discrete_closed_loop(k_r, k_i, omega, tp, dt) -> (4, 4)``
- ``discrete_pole_placement_gains(poles, omega, tp, dt) -> (k_r, k_i)``
- ``validate_poles(poles) -> (4,) complex``: four poles with negative real parts, complex
  ones in conjugate pairs (a clear ``ValueError`` otherwise)
"""

from __future__ import annotations

import numpy as np

from sole_fem.checks import positive


def state_matrices(omega: float, tp: float) -> tuple[np.ndarray, np.ndarray]:
    """(A (3,3), B (3,)) of the LIPM with ZMP lag, state [x_c, ẋ_c, x_z]."""
    omega = positive("omega", omega)
    tp = positive("tp", tp)
    w2 = omega * omega
    A = np.array([[0.0, 1.0, 0.0], [w2, 0.0, -w2], [0.0, 0.0, -1.0 / tp]])
    B = np.array([0.0, 0.0, 1.0 / tp])
    return A, B


def augmented_matrices(omega: float, tp: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ā (4,4), B̄ (4,1)) with the integral state v̇ = x_c appended (reference 0)."""
    A, B = state_matrices(omega, tp)
    Abar = np.zeros((4, 4))
    Abar[:3, :3] = A
    Abar[3, 0] = 1.0
    Bbar = np.zeros((4, 1))
    Bbar[:3, 0] = B
    return Abar, Bbar


def _elementary_symmetric(poles) -> tuple[float, float, float, float]:
    p = np.asarray(poles, dtype=complex)
    e1 = p.sum()
    e2 = sum(p[i] * p[j] for i in range(4) for j in range(i + 1, 4))
    e3 = sum(p[i] * p[j] * p[k] for i in range(4) for j in range(i + 1, 4) for k in range(j + 1, 4))
    e4 = np.prod(p)
    return e1, e2, e3, e4


def validate_poles(poles) -> np.ndarray:
    try:
        p = np.asarray(poles, dtype=complex).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"poles must be 4 numbers (1/s), got {poles!r}") from None
    if p.shape != (4,):
        raise ValueError(f"poles must be 4 numbers (1/s), got {p.size}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"poles must be finite, got {poles!r}")
    if np.any(p.real >= 0):
        raise ValueError(f"poles must have negative real parts (stable), got {poles!r}")
    # complex poles must come in conjugate pairs, else the gains are not real
    if np.abs(np.sort_complex(p) - np.sort_complex(p.conj())).max() > 1e-9 * max(1.0, np.abs(p).max()):
        raise ValueError(f"complex poles must come in conjugate pairs, got {poles!r}")
    return p


def _finite_gains(k_r: np.ndarray, k_i: float, poles):
    if not (np.all(np.isfinite(k_r)) and np.isfinite(k_i)):
        raise ValueError(
            f"poles {poles!r} give non-finite gains (k_r = {k_r.tolist()}, k_i = {k_i}); "
            "allowed: poles small enough for finite gains (a few times the control "
            "rate at most)"
        )
    return k_r, k_i


def pole_placement_gains(poles, omega: float, tp: float) -> tuple[np.ndarray, float]:
    """Closed-form gains placing the four poles of the augmented closed loop.

    Matches λ⁴ + (1 + k_r3)/T_p λ³ − ω²(T_p + k_r2)/T_p λ² − ω²(1 + k_r1 + k_r3)/T_p λ
    − k_i ω²/T_p to Π (λ − λ_j) (``docs/controller.md`` §2):

        k_r3 = −T_p e1 − 1,  k_r2 = −T_p (1 + e2/ω²),
        k_r1 = T_p e3/ω² − 1 − k_r3,  k_i = −T_p e4/ω²

    poles: 4 values (1/s), negative real parts, complex ones in conjugate pairs.
    omega: ω (1/s); tp: T_p (s). Returns (k_r (3,) [dimensionless, s, dimensionless],
    k_i (1/s)).
    """
    p = validate_poles(poles)
    omega = positive("omega", omega)
    tp = positive("tp", tp)
    w2 = omega * omega
    with np.errstate(over="ignore", invalid="ignore"):
        e1, e2, e3, e4 = (complex(e).real for e in _elementary_symmetric(p))
        kr3 = -tp * e1 - 1.0
        kr2 = -tp * (1.0 + e2 / w2)
        kr1 = tp * e3 / w2 - 1.0 - kr3
        ki = -tp * e4 / w2
    return _finite_gains(np.array([kr1, kr2, kr3]), float(ki), poles)


def static_gain(k_r) -> np.ndarray:
    """K_l = [k_r1, k_r2, 1 + k_r3]: makes x = x^d an equilibrium of the closed loop."""
    k_r = np.asarray(k_r, dtype=float)
    return k_r + np.array([0.0, 0.0, 1.0])


def characteristic_polynomial(k_r, k_i: float, omega: float, tp: float) -> np.ndarray:
    """Coefficients (λ⁴, λ³, λ², λ¹, λ⁰) of det(λI − (Ā − B̄K)), K = [k_r, k_i]."""
    k_r = np.asarray(k_r, dtype=float)
    w2 = omega * omega
    return np.array(
        [
            1.0,
            (1.0 + k_r[2]) / tp,
            -w2 * (tp + k_r[1]) / tp,
            -w2 * (1.0 + k_r[0] + k_r[2]) / tp,
            -k_i * w2 / tp,
        ]
    )


def closed_loop_matrix(k_r, k_i: float, omega: float, tp: float) -> np.ndarray:
    """Ā − B̄ K (4,4), continuous time, state [x_c, ẋ_c, x_z, v]."""
    Abar, Bbar = augmented_matrices(omega, tp)
    K = np.concatenate([np.asarray(k_r, dtype=float), [float(k_i)]])[None, :]
    return Abar - Bbar @ K


def discrete_closed_loop(k_r, k_i: float, omega: float, tp: float, dt: float) -> np.ndarray:
    """Closed loop of the 200 Hz scheme (ZOH plant, rectangle-rule integral).

    State s_k = [x_k (3), v_{k−1}]; the tick-k command is
    u_k = −K_r x_k − k_i v_k with v_k = v_{k−1} + dt x_c,k, then
    x_{k+1} = A_d x_k + B_d u_k. Returns the (4,4) matrix with s_{k+1} = M s_k.
    """
    dt = positive("dt", dt)
    Ad, Bd = _discrete_plant(omega, tp, dt)
    k_r = np.asarray(k_r, dtype=float)
    C = np.array([1.0, 0.0, 0.0])
    # u_k = −(K_r + k_i dt C) x_k − k_i v_{k−1}
    gx = k_r + k_i * dt * C
    M = np.zeros((4, 4))
    M[:3, :3] = Ad - np.outer(Bd, gx)
    M[:3, 3] = -Bd * k_i
    M[3, :3] = dt * C
    M[3, 3] = 1.0
    return M


def _discrete_plant(omega: float, tp: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretization (A_d (3,3), B_d (3,)) of the lagged LIPM."""
    from scipy.linalg import expm

    A, B = state_matrices(omega, tp)
    E = np.zeros((4, 4))
    E[:3, :3] = A
    E[:3, 3] = B
    Ed = expm(E * dt)
    return Ed[:3, :3], Ed[:3, 3]


def discrete_pole_placement_gains(poles, omega: float, tp: float, dt: float) -> tuple[np.ndarray, float]:
    """Gains (k_r (3,), k_i) for which the *sampled* loop of ``discrete_closed_loop``
    has its poles exactly at exp(λ_j dt) (Ackermann's formula, repeated poles allowed).

    An alternative to using the continuous gains at 200 Hz (the default, as in the
    paper): it removes the pole shift that the zero-order hold and the rectangle rule
    introduce. poles (1/s), omega (1/s), tp (s), dt (s).
    """
    p = validate_poles(poles)
    omega = positive("omega", omega)
    tp = positive("tp", tp)
    dt = positive("dt", dt)
    Ad, Bd = _discrete_plant(omega, tp, dt)
    C = np.array([1.0, 0.0, 0.0])
    Phi = np.zeros((4, 4))
    Phi[:3, :3] = Ad
    Phi[3, :3] = dt * C
    Phi[3, 3] = 1.0
    Gam = np.zeros(4)
    Gam[:3] = Bd
    ctrb = np.column_stack([np.linalg.matrix_power(Phi, j) @ Gam for j in range(4)])
    coeffs = np.real(np.poly(np.exp(p * dt)))
    phi_of_Phi = sum(c * np.linalg.matrix_power(Phi, 4 - j) for j, c in enumerate(coeffs))
    G = np.linalg.solve(ctrb.T, np.array([0.0, 0.0, 0.0, 1.0])) @ phi_of_Phi
    k_i = float(G[3])
    k_r = G[:3] - k_i * dt * C
    return _finite_gains(k_r, k_i, poles)
