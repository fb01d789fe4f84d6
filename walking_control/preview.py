"""COM by preview control: the cart-table model with jerk input and Kajita's preview
gains (Kajita et al., ICRA 2003; Katayama's integral-action form), and the
pattern generator's settings ``WpgConfig``.

Both axes independently: state x = [c, ċ, c̈], ZMP p = c − (z_c/g) c̈, sampled at dt;
discrete LQ with integral action (weights Q_e on the ZMP error, R on the jerk) and a
preview of ``preview_time`` of the future ZMP reference (1.6 s at 5 ms = 320 samples).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sole_fem.checks import number

__all__ = ["WpgConfig", "cart_table", "preview_gains"]


@dataclass
class WpgConfig:
    """Pattern-generator settings.

    dt: sampling period of the pattern (s), the controller's 5 ms.
    preview_time: preview horizon (s), Kajita's 1.6 s.
    q_e: weight on the ZMP tracking error (1/m²); r: weight on the COM jerk (s⁶/m²).
    gravity: g (m/s²).

    Online pattern (``walking_control.online_wpg``, closed loop only):

    online: True — replan at every detected touchdown (a swing ends at its touchdown,
        the rest of the walk is rebuilt from the measured feet and COM); False — the
        paper's offline pattern, on the plan's clock.
    replan_from_estimate: at a replan, restart the preview controller from the
        estimated COM position and velocity; False (default): keep the pattern's own state,
        so the COM reference stays smooth and the ZMP-COM tracker handles the estimate's
        error (restarting from the noisy estimate made Kajita's stiff preview jerk the
        reference by tens of mm/s; a 6 N·s lateral push in single support then toppled the
        robot, docs/stabilizer.md §2).
    search_speed: how fast a swing foot that has not found the ground at the end of its
        swing keeps going down (m/s).
    search_depth: how far below its planned height it goes at most (m).
    max_wait: after this long without touchdown (s) the foot is taken as landed.
    """

    dt: float = 0.005
    preview_time: float = 1.6
    q_e: float = 1.0
    r: float = 1e-6
    gravity: float = 9.81
    online: bool = True
    replan_from_estimate: bool = False
    search_speed: float = 0.05
    search_depth: float = 0.03
    max_wait: float = 0.6

    def __post_init__(self) -> None:
        for name in ("dt", "preview_time", "q_e", "r", "gravity", "search_speed", "search_depth", "max_wait"):
            number(f"wpg.{name}", getattr(self, name), positive=True)
        for name in ("online", "replan_from_estimate"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"wpg.{name} must be true or false, got {getattr(self, name)!r}")


def cart_table(dt: float, com_height: float, gravity: float = 9.81):
    """(A (3,3), B (3,), C (3,)) of the sampled cart-table model with jerk input."""
    A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([dt**3 / 6.0, dt * dt / 2.0, dt])
    C = np.array([1.0, 0.0, -com_height / gravity])
    return A, B, C


def preview_gains(dt: float, com_height: float, gravity: float, preview_steps: int, q_e: float, r: float):
    """Kajita's preview-control gains (Katayama's integral-action form).

    Returns (G_i, G_x (3,), G_p (preview_steps,)) for the law
    u_k = −G_i Σ_{j≤k} (p_j − p^ref_j) − G_x x_k − Σ_{j=1}^{N} G_p[j−1] p^ref_{k+j}.
    """
    from scipy.linalg import solve_discrete_are

    A, B, C = cart_table(dt, com_height, gravity)
    At = np.zeros((4, 4))
    At[0, 0] = 1.0
    At[0, 1:] = C @ A
    At[1:, 1:] = A
    Bt = np.r_[C @ B, B][:, None]
    It = np.array([1.0, 0.0, 0.0, 0.0])
    Q = q_e * np.outer(It, It)
    R = np.array([[r]])
    P = solve_discrete_are(At, Bt, Q, R)
    S = (R + Bt.T @ P @ Bt)[0, 0]
    K = (Bt.T @ P @ At)[0] / S
    G_i, G_x = K[0], K[1:]
    Ac = At - Bt @ K[None, :]
    X = -Ac.T @ P @ It
    G_p = np.empty(preview_steps)
    G_p[0] = -G_i
    for j in range(1, preview_steps):
        G_p[j] = (Bt[:, 0] @ X) / S
        X = Ac.T @ X
    return G_i, G_x, G_p
