"""Online estimate of the ZMP lag time constant T_p (docs/stabilizer.md §3).

The ZMP-COM tracker (``walking_control.zmp_com``) models the measured ZMP y as a
first-order lag of the commanded one u, ``ẏ = (u − y) / T_p``. Sampled at the control
period with the command held over each tick,

    y_{k+1} = a y_k + (1 − a) u_k,    a = exp(−dt / T_p),

i.e. ``(y_{k+1} − u_k) = a (y_k − u_k)``: one unknown, linear in y − u. A measured ZMP
carries slowly varying offsets (the F/T sensors' bias, the ground-plane height, the
foam's deflection): a 1 mm offset against a regressor of a few millimetres biases a (and
T_p) by tens of percent. So both signals first pass through the same linear filter — a
first difference (removes offsets) and a first-order low-pass at ``band_hz`` (removes
sensor noise); a linear time-invariant filter commutes with the lag, so the filtered
signals ỹ, ũ obey the same ``(ỹ_{k+1} − ũ_k) = a (ỹ_k − ũ_k)``. ``TpEstimator`` estimates
a from them by recursive least squares with exponential forgetting (factor
λ = exp(−dt / memory), the estimate's memory in s), on both horizontal axes, and reports
T_p = −dt / ln a.

Only informative samples update it: both ZMP samples valid (a foot in contact), the
filtered regressor |ỹ − ũ| ≥ ``min_excitation`` (m per tick) and no jump of the command
larger than ``max_command_step`` and no touchdown or lift-off within the last
``1 / band_hz`` s (support switches, where the robot's ZMP does not follow a first-order
lag). The estimate is clipped to
[``tp_min``, ``tp_max``]. Before ``min_samples`` updates it reports its prior (the
configured T_p).

``ZmpComConfig.adapt_gains`` (default off) lets the tracker recompute its
pole-placement gains from the estimate (``ZmpComTracker.set_tp``).

Public API: ``TpEstimatorConfig``, ``TpEstimator(config, tp0, dt)``: ``update(u, y,
valid) -> T_p``, ``tp``, ``samples``, ``reset()``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["TpEstimatorConfig", "TpEstimator"]


@dataclass
class TpEstimatorConfig:
    """Settings of the online T_p estimate.

    enabled: estimate T_p at all (logged either way as NaN when off).
    memory: forgetting time constant of the recursive least squares (s).
    band_hz: cutoff of the low-pass after the first difference (Hz).
    min_excitation: smallest filtered |ỹ − ũ| (m per tick) that updates the estimate.
    max_command_step: a larger change of the commanded ZMP in one tick (m) pauses the
        updates for 1 / band_hz s (support switch).
    tp_min, tp_max: the estimate is clipped to this range (s).
    min_samples: updates before the estimate replaces the prior.
    """

    enabled: bool = True
    memory: float = 1.0
    band_hz: float = 5.0
    min_excitation: float = 2e-6
    max_command_step: float = 0.01
    tp_min: float = 0.01
    tp_max: float = 1.0
    min_samples: int = 50

    def __post_init__(self) -> None:
        for name in ("memory", "band_hz", "min_excitation", "max_command_step", "tp_min", "tp_max"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"tp_estimator.{name} must be a positive number, got {v!r}")
        if not self.tp_min < self.tp_max:
            raise ValueError("tp_estimator.tp_min must be below tp_max")
        if isinstance(self.min_samples, bool) or not isinstance(self.min_samples, int) or self.min_samples < 1:
            raise ValueError(f"tp_estimator.min_samples must be an integer >= 1, got {self.min_samples!r}")
        if not isinstance(self.enabled, bool):
            raise ValueError("tp_estimator.enabled must be true or false")


class TpEstimator:
    """Recursive least squares on the sampled first-order ZMP lag (module docstring).

    tp0: the prior T_p (s) (the tracker's configured one); dt: control period (s).
    """

    def __init__(self, config: TpEstimatorConfig | None, tp0: float, dt: float):
        self.config = config or TpEstimatorConfig()
        self.dt = float(dt)
        self.tp0 = float(tp0)
        self._lam = math.exp(-self.dt / self.config.memory)
        self._a_lo = math.exp(-self.dt / self.config.tp_min)
        self._a_hi = math.exp(-self.dt / self.config.tp_max)
        self.reset()

    def reset(self) -> None:
        self._a = math.exp(-self.dt / self.tp0)
        self._P = 1e12  # a vague prior on a: the filtered signals are ~1e-5 m per tick
        self._raw: tuple[float, float, float, float] | None = None  # (u, y) of the previous tick
        self._filt = [0.0, 0.0, 0.0, 0.0]  # filtered Δu, Δy per axis: ux, uy, yx, yy
        self._prev_filt: list[float] | None = None
        self._quiet = 0  # ticks to wait after a command jump
        self.samples = 0

    @property
    def tp(self) -> float:
        """The current estimate of T_p (s); the prior until ``min_samples`` updates."""
        if self.samples < self.config.min_samples:
            return self.tp0
        return -self.dt / math.log(self._a)

    def update(self, u, y, valid: bool, switch: bool = False) -> float:
        """One tick: u = commanded ZMP (2,) applied over this tick, y = measured ZMP (2,)
        now (m); valid: whether y is a measurement (a foot in contact); switch: a foot
        touched down or lifted off this tick (the updates pause as after a command jump).
        Returns T_p (s)."""
        cfg = self.config
        raw = (float(u[0]), float(u[1]), float(y[0]), float(y[1]))
        if not (valid and cfg.enabled and all(map(math.isfinite, raw))):
            self._raw = self._prev_filt = None  # restart the filters at the next sample
            return self.tp
        prev = self._raw
        self._raw = raw
        if prev is None:
            return self.tp
        if switch or max(abs(raw[0] - prev[0]), abs(raw[1] - prev[1])) > cfg.max_command_step:
            self._quiet = int(math.ceil(1.0 / (cfg.band_hz * self.dt)))
        beta = 1.0 - math.exp(-2.0 * math.pi * cfg.band_hz * self.dt)
        f = self._filt
        for i in range(4):
            f[i] += beta * ((raw[i] - prev[i]) - f[i])
        pf = self._prev_filt
        self._prev_filt = list(f)
        if pf is None:
            return self.tp
        if self._quiet > 0:
            self._quiet -= 1
            return self.tp
        a, P, lam = self._a, self._P, self._lam
        for ax in (0, 1):
            phi = pf[2 + ax] - pf[ax]  # ỹ_k − ũ_k
            target = f[2 + ax] - pf[ax]  # ỹ_{k+1} − ũ_k
            if abs(phi) < cfg.min_excitation:
                continue
            k = P * phi / (lam + phi * P * phi)
            a += k * (target - phi * a)
            P = (P - k * phi * P) / lam
            self.samples += 1
        self._a = min(max(a, self._a_lo), self._a_hi)
        self._P = min(P, 1e14)
        return self.tp
