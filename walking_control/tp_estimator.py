"""Online estimate of the ZMP lag time constant T_p (docs/stabilizer.md §3).

The ZMP-COM tracker (``walking_control.zmp_com``) models the measured ZMP y as a
first-order lag of the commanded one u, ``ẏ = (u − y) / T_p``. Sampled at the control
period with the command held over each tick,

    y_{k+1} = a y_k + (1 − a) u_k,    a = exp(−dt / T_p),

i.e. ``(y_{k+1} − u_k) = a (y_k − u_k)``: one unknown, linear in the regressor
φ_k = y_k − u_k, observed on both horizontal axes. ``TpEstimator`` estimates a by
recursive least squares with exponential forgetting (factor λ = exp(−dt / memory), the
estimate's memory in s), and reports T_p = −dt / ln a.

Only informative samples update it: both ZMP samples valid (a foot in contact at both
ticks), |φ| ≥ ``min_excitation`` (below, sensor noise dominates the regressor and biases
a towards 0) and no jump of the command larger than ``max_command_step`` (a support
switch, where the lag model does not hold). The estimate is clipped to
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
    min_excitation: smallest |y − u| (m) that updates the estimate.
    max_command_step: a larger change of the commanded ZMP in one tick (m) skips the
        sample (support switch).
    tp_min, tp_max: the estimate is clipped to this range (s).
    min_samples: updates before the estimate replaces the prior.
    """

    enabled: bool = True
    memory: float = 1.0
    min_excitation: float = 1e-3
    max_command_step: float = 0.01
    tp_min: float = 0.01
    tp_max: float = 1.0
    min_samples: int = 50

    def validate(self) -> None:
        for name in ("memory", "min_excitation", "max_command_step", "tp_min", "tp_max"):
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
        self.config.validate()
        self.dt = float(dt)
        self.tp0 = float(tp0)
        self._lam = math.exp(-self.dt / self.config.memory)
        self._a_lo = math.exp(-self.dt / self.config.tp_min)
        self._a_hi = math.exp(-self.dt / self.config.tp_max)
        self.reset()

    def reset(self) -> None:
        self._a = math.exp(-self.dt / self.tp0)
        self._P = 1e4  # 1/m²: a vague prior on a
        self._prev = None  # (u_k, y_k) of the previous tick
        self.samples = 0

    @property
    def tp(self) -> float:
        """The current estimate of T_p (s); the prior until ``min_samples`` updates."""
        if self.samples < self.config.min_samples:
            return self.tp0
        return -self.dt / math.log(self._a)

    def update(self, u, y, valid: bool) -> float:
        """One tick: u = commanded ZMP (2,) applied over this tick, y = measured ZMP (2,)
        now (m); valid: whether y is a measurement (a foot in contact). Returns T_p (s)."""
        cfg = self.config
        ux, uy = float(u[0]), float(u[1])
        yx, yy = float(y[0]), float(y[1])
        ok = valid and math.isfinite(ux + uy + yx + yy)
        prev = self._prev
        self._prev = (ux, uy, yx, yy) if ok else None
        if not (ok and prev is not None and cfg.enabled):
            return self.tp
        pux, puy, pyx, pyy = prev
        if max(abs(ux - pux), abs(uy - puy)) > cfg.max_command_step:
            return self.tp
        a, P, lam = self._a, self._P, self._lam
        for phi, target in ((pyx - pux, yx - pux), (pyy - puy, yy - puy)):
            if abs(phi) < cfg.min_excitation:
                continue
            k = P * phi / (lam + phi * P * phi)
            a += k * (target - phi * a)
            P = (P - k * phi * P) / lam
            self.samples += 1
        self._a = min(max(a, self._a_lo), self._a_hi)
        self._P = min(P, 1e6)
        return self.tp
