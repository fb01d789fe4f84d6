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

import numpy as np

from walking_control.tp_estimator_kernels import PARAMS, STATE, STATE_SIZE, tp_of, tp_update

_F8 = np.dtype(np.float64)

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

    tp0: the prior T_p (s) (the tracker's configured one); dt: control period (s). The
    configuration is read here, once (``tp_estimator_kernels.PARAMS``).
    """

    def __init__(self, config: TpEstimatorConfig | None, tp0: float, dt: float):
        self.config = config or TpEstimatorConfig()
        self.dt = float(dt)
        self.tp0 = float(tp0)
        cfg = self.config
        # the fixed parameters of ``tp_estimator_kernels.tp_update`` (read here, once)
        params = {
            "enabled": float(cfg.enabled),
            "max_command_step": cfg.max_command_step,
            "quiet_ticks": int(math.ceil(1.0 / (cfg.band_hz * self.dt))),  # ticks paused after a jump
            "beta": 1.0 - math.exp(-2.0 * math.pi * cfg.band_hz * self.dt),
            "min_excitation": cfg.min_excitation,
            "lam": math.exp(-self.dt / cfg.memory),
            "a_lo": math.exp(-self.dt / cfg.tp_min),
            "a_hi": math.exp(-self.dt / cfg.tp_max),
            "tp0": self.tp0,
            "min_samples": cfg.min_samples,
            "dt": self.dt,
        }
        self._params = np.array([float(params[k]) for k in PARAMS])
        self.reset()

    def reset(self) -> None:
        self._s = np.zeros(STATE_SIZE)  # no previous sample, filters at rest, not quiet
        self._s[STATE["a"]] = math.exp(-self.dt / self.tp0)
        self._s[STATE["P"]] = 1e12  # a vague prior on a: the filtered signals are ~1e-5 m per tick

    @property
    def samples(self) -> int:
        """Updates of the estimate so far."""
        return int(self._s[STATE["samples"]])

    @property
    def tp(self) -> float:
        """The current estimate of T_p (s); the prior until ``min_samples`` updates."""
        return float(tp_of(self._s, self._params))

    def update(self, u, y, valid: bool, switch: bool = False) -> float:
        """One tick: u = commanded ZMP (2,) applied over this tick, y = measured ZMP (2,)
        now (m); valid: whether y is a measurement (a foot in contact); switch: a foot
        touched down or lifted off this tick (the updates pause as after a command jump).
        Returns T_p (s) (one kernel: ``tp_estimator_kernels.tp_update``)."""
        if type(u) is not np.ndarray or type(y) is not np.ndarray or u.dtype != _F8 or y.dtype != _F8:
            u, y = np.asarray(u, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
        tp = tp_update(self._s, self._params, u, y, bool(valid), bool(switch))
        if math.isnan(tp):
            raise ValueError(f"TpEstimator.update needs (2,) ZMPs, got {u!r} and {y!r}")
        return tp
