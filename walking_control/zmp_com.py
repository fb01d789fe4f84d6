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
(``SlidingIntegral``: a ring buffer of the time-stamped samples e·dt, each one
forgotten once it is ``window`` old — round(window/dt) samples at a constant dt — and
the sum re-added exactly (``math.fsum``) at the first sample after 4096 removals so that
rounding does not accumulate; one tick of the tracker is one compiled kernel,
``walking_control.zmp_com_kernels.track``). Note that a windowed integral has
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

The gains, the closed-loop matrices and their discretization are in
``walking_control.pole_placement`` (re-exported here).

Public API
----------
- ``ZmpComConfig``: poles, T_p, COM height, g, window, dt (paper defaults).
- ``SlidingIntegral(window, dim=2)``: ``add(e, dt, t) -> value``, ``value``, ``reset()``
- ``ZmpComTracker(config)``: ``update(com_ref, comd_ref, zmp_ref, com_meas, comd_meas,
  zmp_meas, dt) -> zmp_cmd (2,)``, ``reset()``, ``k_r``, ``k_i``, ``omega``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sole_fem.checks import positive, time_step, vec2
from walking_control.pole_placement import (
    augmented_matrices,
    characteristic_polynomial,
    closed_loop_matrix,
    discrete_closed_loop,
    discrete_pole_placement_gains,
    pole_placement_gains,
    state_matrices,
    static_gain,
    validate_poles,
)
from walking_control.zmp_com_kernels import track, window_add

_F8 = np.dtype(np.float64)

__all__ = [
    "SlidingIntegral",
    "ZmpComConfig",
    "ZmpComTracker",
    "augmented_matrices",
    "characteristic_polynomial",
    "closed_loop_matrix",
    "discrete_closed_loop",
    "discrete_pole_placement_gains",
    "pole_placement_gains",
    "state_matrices",
    "static_gain",
]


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
    dt: nominal control period (s), the sampling of ``discrete_gains``.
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
        if not self.window > self.dt:
            raise ValueError(
                f"zmp_com.window must be longer than one tick (> zmp_com.dt = {self.dt} s), got {self.window!r}"
            )
        self._check_sampled_loop(validate_poles(self.all_poles()))

    def _check_sampled_loop(self, poles) -> None:
        """The gains of these poles must keep the loop sampled at dt stable (docs/controller.md §2)."""
        omega = self.omega()
        if self.discrete_gains:
            k_r, k_i = discrete_pole_placement_gains(poles, omega, self.tp, self.dt)
        else:
            k_r, k_i = pole_placement_gains(poles, omega, self.tp)
        radius = float(np.abs(np.linalg.eigvals(discrete_closed_loop(k_r, k_i, omega, self.tp, self.dt))).max())
        if not radius < 1.0:
            shown = ", ".join(f"{complex(p):.4g}" if p.imag else f"{p.real:.4g}" for p in poles)
            raise ValueError(
                f"zmp_com.poles ({shown}) 1/s make the loop sampled at dt = {self.dt} s unstable (spectral "
                f"radius {radius:.3g} >= 1); allowed: poles whose sampled loop is stable, real ones above "
                f"about -2/dt = {-2.0 / self.dt:.4g} 1/s"
            )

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


class SlidingIntegral:
    """∫ e dt over the last ``window`` seconds, rectangle rule, exact forgetting.

    Each ``add(e, dt, t)`` stores the sample e·dt with its time stamp t (s); samples with
    t_now − t_sample ≥ window are dropped (the sample of the current tick always counts).
    With a constant dt the window holds round(window/dt) samples: 80 at 400 ms / 5 ms.
    ``dim``: size of e (2 for the x and y axes). Units: value in (unit of e)·s. The
    samples live in a ring buffer that doubles when full
    (``walking_control.zmp_com_kernels.window_add``).
    """

    def __init__(self, window: float, dim: int = 2):
        self.window = positive("window", window)
        self.dim = int(dim)
        self.reset()

    def reset(self) -> None:
        # the ring buffer of ``zmp_com_kernels.window_add`` (it doubles when full)
        self._times = np.empty(128)
        self._samples = np.empty((128, self.dim))
        self._ring = np.zeros(3, dtype=np.int64)  # oldest, count, removals since the re-sum
        self._sum = np.zeros(self.dim)

    @property
    def value(self) -> np.ndarray:
        """Current windowed integral (dim,)."""
        return self._sum.copy()

    def __len__(self) -> int:
        return int(self._ring[1])

    def add(self, e, dt: float, t: float) -> np.ndarray:
        """Add sample e (dim,) over dt (s) at time t (s); return the windowed integral."""
        try:
            vals = np.array([float(x) for x in np.ravel(e)])
        except (TypeError, ValueError):
            raise ValueError(f"SlidingIntegral.add needs {self.dim} numbers, got {e!r}") from None
        if len(vals) != self.dim:
            raise ValueError(f"SlidingIntegral.add needs {self.dim} numbers, got {len(vals)}")
        self._resum_if_due()
        dt, t = float(dt), float(t)
        while self._check(window_add(self._times, self._samples, self._ring, self._sum, vals, dt, t, self.window), t):
            pass
        return self._sum.copy()

    def _resum_if_due(self) -> None:
        """Re-add the samples exactly (``math.fsum``) once 4096 have been forgotten, so
        that the running sum's rounding cannot accumulate."""
        if self._ring[2] >= 4096:
            head, count, cap = int(self._ring[0]), int(self._ring[1]), len(self._times)
            rows = self._samples[(head + np.arange(count)) % cap]
            self._sum[:] = [math.fsum(rows[:, i].tolist()) for i in range(self.dim)]
            self._ring[2] = 0

    def _check(self, code: int, t: float) -> bool:
        """Act on a ``window_add`` code: True to retry (the buffer was full and has
        doubled), False when added; time going backwards raises ``ValueError``."""
        if code == -2:
            last = self._times[(self._ring[0] + self._ring[1] - 1) % len(self._times)]
            raise ValueError(f"time went backwards in SlidingIntegral ({t} < {last} s)")
        if code != -3:
            return False
        head, count, cap = int(self._ring[0]), int(self._ring[1]), len(self._times)
        order = (head + np.arange(count)) % cap
        times, samples = np.empty(2 * cap), np.empty((2 * cap, self.dim))
        times[:count], samples[:count] = self._times[order], self._samples[order]
        self._times, self._samples = times, samples
        self._ring[0] = 0
        return True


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
        self._lim = float(cfg.zmp_cmd_offset_limit)
        self._integral = SlidingIntegral(cfg.window, dim=2)
        self._set_gains(self.k_r, self.k_i)
        self.reset()

    def _set_gains(self, k_r, k_i) -> None:
        self.k_r, self.k_i = np.asarray(k_r, dtype=float), float(k_i)
        self.k_l = static_gain(self.k_r)
        # ``zmp_com_kernels.track``'s gains: K_r, k_i, the clamp and the window (s)
        self._gains = np.array([*(float(k) for k in self.k_r), self.k_i, self._lim, self._integral.window])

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
        """One tick (``zmp_com_kernels.track``): the commanded ZMP (2,), m."""
        vecs = (com_ref, comd_ref, zmp_ref, com_meas, comd_meas, zmp_meas)
        nd = np.ndarray  # 1-D float arrays as they are (written out: quicker than a loop)
        if not (
            type(com_ref) is nd
            and type(comd_ref) is nd
            and type(zmp_ref) is nd
            and type(com_meas) is nd
            and type(comd_meas) is nd
            and type(zmp_meas) is nd
            and com_ref.ndim == comd_ref.ndim == zmp_ref.ndim == com_meas.ndim == comd_meas.ndim == zmp_meas.ndim == 1
            and com_ref.dtype == comd_ref.dtype == zmp_ref.dtype == _F8
            and com_meas.dtype == comd_meas.dtype == zmp_meas.dtype == _F8
        ):
            try:
                X = np.array(vecs, dtype=float)
            except (TypeError, ValueError):
                X = None
            if X is None or X.shape != (6, 2):
                self._explain_bad_input(*vecs)
            assert X is not None  # _explain_bad_input raised otherwise
            vecs = tuple(X)
        if type(dt) is not float:
            dt = time_step(dt)
        integ, out = self._integral, np.empty(8)
        t = self._t + dt
        while True:
            code = track(*vecs, dt, t, self._gains, integ._times, integ._samples, integ._ring, integ._sum, out)
            if code == 0:
                break
            if code == -1:
                time_step(dt)
                self._explain_bad_input(*vecs)
            if code == -4:  # the exact re-sum first
                integ._resum_if_due()
            elif not integ._check(code, t):
                break
        self._t = t
        self.integral = out[2:4]
        self.last_cmd = out[0:2]
        return out[4:6]  # the kernel's copy of the command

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
