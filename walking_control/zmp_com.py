"""ZMP-COM tracking (paper §III, ``docs/controller.md`` §2).

The linear inverted pendulum with a lagging ZMP, one horizontal axis at a time
(everything on x repeats on y):

    state  x = [x_c, ẋ_c, x_z]  (COM position m, COM velocity m/s, measured ZMP m)
    ẋ = A x + B x^c_z,   A = [[0, 1, 0], [ω², 0, −ω²], [0, 0, −1/T_p]],  B = [0, 0, 1/T_p]ᵀ

with ω² = g / z_c (1/s²) and T_p (s) the lag of the real ZMP behind the commanded
one. The integral state is v̇ = x_c − x^d_c (m·s). The control law is

    x^c_z = K_l x^d − K_r x − k_i v,     K_l = K_r + [0, 0, 1]

i.e. ``zmp_cmd = zmp_ref − K_r (x − x^d) − k_i v``. ``pole_placement_gains`` gives
(K_r, k_i) in closed form so that the augmented closed loop Ā − B̄ [K_r, k_i] has the
requested poles (the paper: (−4, −4, −3, −ω), T_p = 0.11 s).

Anti-windup: the integral v is taken over a sliding window of the last 400 ms only
(``SlidingIntegral``: a queue of the time-stamped samples e·dt, each one forgotten
once it is ``window`` old — round(window/dt) samples at a constant dt — and the sum
re-added exactly every 4096 removals so that rounding does not accumulate). Note that a windowed integral has
a finite DC gain W: a constant error e gives v = W e, so a static bias b of the
measured COM is not removed but reduced, to e = b (1 + k_r3)/(1 + k_r3 + k_r1 + k_i W)
= −0.71 b for the paper's gains (−0.96 b without the integral term; tested).

Discretization (dt = 5 ms, HRP-4's 200 Hz loop): the *continuous* gains are used
unchanged; the controller is evaluated once per tick, the commanded ZMP held
constant over the tick (zero-order hold) and the integral accumulated by the
rectangle rule (v_k = v_{k−1} + dt · e_k, e_k included in the command of tick k).
``discrete_closed_loop(k_r, k_i, omega, tp, dt)`` builds the exact ZOH closed loop of
that scheme (with a pure integrator); its eigenvalues lie inside the unit circle and
close to exp(λ_j dt): for the paper's poles the equivalent continuous poles log(z)/dt
are −4.44, −3.83 ± 1.20j, −2.41 s⁻¹ (targets −4, −4, −3, −3.55; the double pole is
very sensitive to the half-tick delay of the hold). ``discrete_pole_placement_gains``
(``ZmpComConfig.discrete_gains = True``) places the sampled poles exactly at
exp(λ_j dt) instead; its gains differ from the continuous ones by about 1 %.

Public API
----------
- ``ZmpComConfig``: poles, T_p, COM height, g, window, dt (paper defaults).
- ``state_matrices(omega, tp) -> (A, B)``, ``augmented_matrices(omega, tp) -> (Ā, B̄)``
- ``pole_placement_gains(poles, omega, tp) -> (k_r (3,), k_i)``
- ``static_gain(k_r) -> K_l (3,)``
- ``characteristic_polynomial(k_r, k_i, omega, tp) -> (5,)`` coefficients (λ⁴ … λ⁰)
- ``discrete_closed_loop(k_r, k_i, omega, tp, dt) -> (4, 4)``
- ``discrete_pole_placement_gains(poles, omega, tp, dt) -> (k_r, k_i)`` (optional)
- ``SlidingIntegral(window, dim=2)``: ``add(e, dt, t) -> value``, ``value``, ``reset()``
- ``ZmpComTracker(config)``: ``update(com_ref, comd_ref, zmp_ref, com_meas, comd_meas,
  zmp_meas, dt) -> zmp_cmd (2,)``, ``reset()``, ``k_r``, ``k_i``, ``omega``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from sole_fem.checks import positive, time_step, vec2


@dataclass
class ZmpComConfig:
    """Gains and timing of the ZMP-COM tracker (paper values).

    poles: closed-loop poles (1/s), real parts < 0. Three entries plus
        ``omega_pole = True`` means the fourth pole is −ω (the paper's (−4, −4, −3, −ω));
        with ``omega_pole = False`` give all four.
    tp: ZMP lag time constant T_p (s).
    com_height: COM height z_c above the soles (m), ω = sqrt(g / z_c).
    gravity: g (m/s²).
    window: length of the sliding integration window (s), the paper's anti-windup.
    dt: nominal control period (s); sizes the integration ring buffer.
    zmp_cmd_offset_limit: clamp on |zmp_cmd − zmp_ref| per axis (m); the support-area
        projection of the distribution layer bounds the command anyway, this only
        keeps a wild measurement from producing a huge command.
    discrete_gains: False (paper, default): the continuous closed-form gains are used
        at 200 Hz; True: ``discrete_pole_placement_gains`` puts the poles of the sampled
        loop exactly at exp(λ dt).
    adapt_gains: recompute the gains from the online T_p estimate
        (``walking_control.tp_estimator``, ``ZmpComTracker.set_tp``); False keeps ``tp``.
    """

    poles: tuple = (-4.0, -4.0, -3.0)
    omega_pole: bool = True
    tp: float = 0.11
    com_height: float = 0.78
    gravity: float = 9.81
    window: float = 0.4
    dt: float = 0.005
    zmp_cmd_offset_limit: float = 0.3
    discrete_gains: bool = False
    adapt_gains: bool = False

    def __post_init__(self) -> None:
        for name in ("tp", "com_height", "gravity", "window", "zmp_cmd_offset_limit"):
            positive(name, getattr(self, name))
        time_step(self.dt)
        _validate_poles(self.all_poles())

    def omega(self) -> float:
        """ω = sqrt(g / z_c) (1/s)."""
        positive("com_height", self.com_height)
        positive("gravity", self.gravity)
        return math.sqrt(self.gravity / self.com_height)

    def all_poles(self) -> tuple:
        """The four closed-loop poles (1/s)."""
        poles = tuple(self.poles)
        if self.omega_pole:
            if len(poles) != 3:
                raise ValueError(f"with omega_pole = True give 3 poles (the 4th is −ω), got {len(poles)}")
            return poles + (-self.omega(),)
        if len(poles) != 4:
            raise ValueError(f"with omega_pole = False give 4 poles, got {len(poles)}")
        return poles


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


def _validate_poles(poles) -> np.ndarray:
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
    p = _validate_poles(poles)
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
    p = _validate_poles(poles)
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


class SlidingIntegral:
    """∫ e dt over the last ``window`` seconds, rectangle rule, exact forgetting.

    Each ``add(e, dt, t)`` stores the sample e·dt with its time stamp t (s); samples with
    t_now − t_sample ≥ window are dropped (the sample of the current tick always counts).
    With a constant dt the window holds round(window/dt) samples: 80 at 400 ms / 5 ms.
    ``dim``: size of e (2 for the x and y axes). Units: value in (unit of e)·s.
    """

    def __init__(self, window: float, dim: int = 2):
        self.window = positive("window", window)
        self.dim = int(dim)
        self.reset()

    def reset(self) -> None:
        self._buf: deque = deque()
        self._sum = [0.0] * self.dim
        self._pops = 0

    @property
    def value(self) -> np.ndarray:
        """Current windowed integral (dim,)."""
        return np.array(self._sum)

    def __len__(self) -> int:
        return len(self._buf)

    def add(self, e, dt: float, t: float) -> np.ndarray:
        """Add sample e (dim,) over dt (s) at time t (s); return the windowed integral."""
        try:
            vals = [float(x) for x in np.ravel(e)]
        except (TypeError, ValueError):
            raise ValueError(f"SlidingIntegral.add needs {self.dim} numbers, got {e!r}") from None
        if len(vals) != self.dim:
            raise ValueError(f"SlidingIntegral.add needs {self.dim} numbers, got {len(vals)}")
        return np.array(self._add(vals, float(dt), float(t)))

    def _add(self, vals: list, dt: float, t: float) -> list:
        buf = self._buf
        if buf and t < buf[-1][0]:
            raise ValueError(f"time went backwards in SlidingIntegral ({t} < {buf[-1][0]} s)")
        inc = [v * dt for v in vals]
        buf.append((t, inc))
        total = [a + b for a, b in zip(self._sum, inc)]
        # tolerance: a sample exactly `window` old (up to rounding of t) is forgotten
        horizon = self.window - 1e-9 * max(1.0, abs(t))
        while buf and t - buf[0][0] >= horizon:
            _, old = buf.popleft()
            total = [a - b for a, b in zip(total, old)]
            self._pops += 1
        if self._pops >= 4096:  # re-sum now and then so rounding cannot accumulate
            total = [math.fsum(sample[i] for _, sample in buf) for i in range(self.dim)]
            self._pops = 0
        self._sum = total
        return total


class ZmpComTracker:
    """The paper's ZMP-COM tracker for both horizontal axes (see module docstring).

    ``update(...)`` returns the commanded ZMP (2,) in the world frame (m):

        zmp_cmd = zmp_ref − K_r (x − x^d) − k_i v,   v = ∫_{t−window}^{t} (c − c^d) dt

    with x = [com, comd, zmp] measured and x^d the pattern's reference. All inputs are
    world-frame 2-vectors (m, m/s). The last command and the integral are exposed as
    ``last_cmd`` and ``integral`` for logging.
    """

    def __init__(self, config: ZmpComConfig | None = None):
        self.config = config or ZmpComConfig()
        cfg = self.config
        self.omega = cfg.omega()
        self.tp = float(cfg.tp)
        if cfg.discrete_gains:
            self.k_r, self.k_i = discrete_pole_placement_gains(cfg.all_poles(), self.omega, self.tp, cfg.dt)
        else:
            self.k_r, self.k_i = pole_placement_gains(cfg.all_poles(), self.omega, self.tp)
        self._set_gains(self.k_r, self.k_i)
        self._lim = float(cfg.zmp_cmd_offset_limit)
        self._integral = SlidingIntegral(cfg.window, dim=2)
        self.reset()

    def _set_gains(self, k_r, k_i) -> None:
        self.k_r, self.k_i = np.asarray(k_r, dtype=float), float(k_i)
        self.k_l = static_gain(self.k_r)
        self._k = tuple(float(k) for k in self.k_r)

    def set_tp(self, tp: float) -> None:
        """Re-place the poles for a new ZMP lag T_p (s) (the online estimate)."""
        tp = positive("tp", tp)
        cfg = self.config
        if cfg.discrete_gains:
            k_r, k_i = discrete_pole_placement_gains(cfg.all_poles(), self.omega, tp, cfg.dt)
        else:
            k_r, k_i = pole_placement_gains(cfg.all_poles(), self.omega, tp)
        self.tp = tp
        self._set_gains(k_r, k_i)

    def reset(self) -> None:
        self._integral.reset()
        self._t = 0.0
        self.last_cmd: np.ndarray | None = None
        self.integral = np.zeros(2)

    def update(self, com_ref, comd_ref, zmp_ref, com_meas, comd_meas, zmp_meas, dt: float) -> np.ndarray:
        try:
            X = np.array((com_ref, comd_ref, zmp_ref, com_meas, comd_meas, zmp_meas), dtype=float)
        except (TypeError, ValueError):
            X = None
        if X is None or X.shape != (6, 2) or not np.isfinite(X).all():
            self._explain_bad_input(com_ref, comd_ref, zmp_ref, com_meas, comd_meas, zmp_meas)
        assert X is not None  # _explain_bad_input raised otherwise
        dt = time_step(dt)
        (crx, cry), (cdrx, cdry), (zrx, zry), (cmx, cmy), (cdmx, cdmy), (zmx, zmy) = X.tolist()
        self._t += dt
        ex, ey = cmx - crx, cmy - cry
        vx, vy = self._integral._add([ex, ey], dt, self._t)
        self.integral = np.array((vx, vy))
        k1, k2, k3 = self._k
        ki = self.k_i
        lim = self._lim
        ox = -(k1 * ex + k2 * (cdmx - cdrx) + k3 * (zmx - zrx)) - ki * vx
        oy = -(k1 * ey + k2 * (cdmy - cdry) + k3 * (zmy - zry)) - ki * vy
        ox = min(max(ox, -lim), lim)
        oy = min(max(oy, -lim), lim)
        cmd = np.array((zrx + ox, zry + oy))
        self.last_cmd = cmd
        return cmd.copy()

    @staticmethod
    def _explain_bad_input(*vectors) -> None:
        names = ("com_ref", "comd_ref", "zmp_ref", "com_meas", "comd_meas", "zmp_meas")
        for name, v in zip(names, vectors):
            try:
                a = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be a 2-vector (x, y) of numbers, got {v!r}") from None
            vec2(name, a)
        raise ValueError("the ZMP-COM tracker inputs must be six finite 2-vectors")
