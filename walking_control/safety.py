"""Sensor checks and the fallback modes of the controller (docs/stabilizer.md §5).

A reading that cannot be trusted must not reach a joint command, and one bad reading
must not stop a walking robot. ``SensorGuard.check`` looks at every channel of a tick's
``SensorReadings`` and replaces what it rejects by the best substitute at hand:

===============  ==============================================  ==========================
channel          rejected when                                   bridged by
===============  ==============================================  ==========================
time             not finite, or not after the previous reading   previous t + dt (all
                                                                 channels then held)
encoders (each)  not finite; beyond the joint limits by more      the previous joint command
                 than ``encoder_margin``; stuck: the same value   (the robot is position
                 bit for bit for ``stuck_ticks`` readings while   controlled)
                 its command moved by ``stuck_motion`` or more
                 (counted while the reading is that far from
                 its command)
joint rates      not finite, or beyond 2 × the joint speed limit  0
IMU orientation  not finite, not a rotation (‖RᵀR − I‖ > 1e-3),   the last accepted one
                 or it turned from the last accepted one by more  turned by the gyro
                 than the gyro allows (|ω| dt + ``imu_jump``)
gyro             not finite, or above ``gyro_max``                the last accepted one
F/T (each foot)  not finite, or |F| above ``force_factor`` M g,   the last accepted one;
                 or a pull (F_z < −``pull_max``)                  its admittance holds
===============  ==============================================  ==========================

A channel still bridged after ``hold_time`` makes the ``Supervisor`` leave the nominal
mode for **degraded** (the paper's ``rigid`` tracking: no ZMP-COM feedback, the foot
offsets leak back to the references, touchdowns also taken at the plan's clock); after
``recover_time`` of clean readings it returns to nominal. Degraded for longer than
``degraded_time``, or ``qp_failures`` whole-body QP failures in a row (ProxSuite's
status not ``PROXQP_SOLVED``; the command is held meanwhile), latch a **safe stop**:
the pattern takes no further footstep (``OnlinePattern.stop``: the current step
finishes, the last double support goes to the middle of the feet, the robot holds).
Every mode change and rejected channel is recorded in ``Supervisor.events`` with its
time and reason.

Public API: ``SafetyConfig``, ``SensorGuard(model, config, mass, dt)``:
``check(sensors, q_cmd_prev) -> (SensorReadings, flags)``, ``FLAGS``; the modes'
``Supervisor`` and ``MODES`` are in ``walking_control.supervisor`` (also importable
from here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sole_fem.geometry import rotvec_matrix
from walking_control.safety_kernels import keep_size, keep_slots, readings_clean
from walking_control.sensors import SensorReadings

__all__ = ["SafetyConfig", "SensorGuard", "FLAGS"]

#: bit of each channel in the per-tick ``flags`` mask
FLAGS = {"time": 1, "encoders": 2, "joint_rates": 4, "imu": 8, "gyro": 16, "ft_right": 32, "ft_left": 64}
_F8 = np.dtype(np.float64)


@dataclass
class SafetyConfig:
    """Plausibility bounds and fallback timing.

    force_factor: an F/T force above this many times M g is implausible (-).
    pull_max: a foot cannot pull on the ground by more than this (N).
    imu_jump: orientation change allowed beyond what the gyro explains (rad per tick).
    gyro_max: largest plausible angular rate (rad/s).
    encoder_margin: tolerance beyond the joint limits (rad).
    stuck_ticks, stuck_motion: an encoder repeating its value bit for bit for this many
        ticks while its command moved by at least ``stuck_motion`` (rad) is stuck.
    hold_time: how long a rejected channel is bridged before the degraded mode (s).
    recover_time: clean time that ends the degraded mode (s).
    degraded_time: degraded time that latches a safe stop (s).
    qp_failures: consecutive failed whole-body QP solves that latch a safe stop.
    """

    force_factor: float = 3.0
    pull_max: float = 50.0
    imu_jump: float = 0.02
    gyro_max: float = 20.0
    encoder_margin: float = 0.05
    stuck_ticks: int = 10
    stuck_motion: float = 0.005
    hold_time: float = 0.1
    recover_time: float = 0.2
    degraded_time: float = 1.0
    qp_failures: int = 5

    def __post_init__(self) -> None:
        for name in (
            "force_factor",
            "pull_max",
            "imu_jump",
            "gyro_max",
            "encoder_margin",
            "stuck_motion",
            "hold_time",
            "recover_time",
            "degraded_time",
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"safety.{name} must be a positive number, got {v!r}")
        for name in ("stuck_ticks", "qp_failures"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"safety.{name} must be an integer >= 1, got {v!r}")


def _finite6(v) -> bool:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        return False
    return a.shape == (6,) and bool(np.isfinite(a).all())


class SensorGuard:
    """Checks and bridges each tick's readings (see module docstring).

    model: the Pinocchio model (joint limits, speed limits); mass: robot mass (kg);
    dt: control period (s).
    """

    def __init__(
        self, model, config: SafetyConfig | None = None, mass: float = 39.0, dt: float = 0.005, gravity: float = 9.81
    ):
        self.config = config or SafetyConfig()
        self.nj = model.nv - 6
        self.dt = float(dt)
        m = self.config.encoder_margin
        self._lo = np.asarray(model.lowerPositionLimit[7:], dtype=float) - m
        self._hi = np.asarray(model.upperPositionLimit[7:], dtype=float) + m
        self._vmax = 2.0 * np.asarray(model.velocityLimit[6:], dtype=float)
        mid = np.concatenate((0.5 * (self._lo + self._hi), np.zeros(self.nj)))
        half = np.concatenate((0.5 * (self._hi - self._lo), self._vmax))
        self._fmax = self.config.force_factor * mass * gravity
        c = self.config
        # the clean kernel's constants: the ranges, then its parameters
        params = [c.stuck_motion, c.gyro_max, self.dt, c.imu_jump, self._fmax, c.pull_max]
        self._consts = np.concatenate((mid, half, params))
        self._shape_q = (self.nj,)
        # what is kept from tick to tick, in one array (``safety_kernels.keep_slots``; the
        # clean kernel writes it): views of the last accepted IMU orientation, encoders,
        # gyro, wrenches (right, left) and the stuck-encoder counters
        self._keep = np.zeros(keep_size(self.nj))
        sl = {k: slice(*v) for k, v in keep_slots(self.nj).items()}
        self._R = self._keep[sl["R"]].reshape(3, 3)
        self._q = self._keep[sl["q"]]
        self._gyro = self._keep[sl["gyro"]]
        self._ft = self._keep[sl["ft"]].reshape(2, 6)
        self._same = self._keep[sl["same"]]
        self.reset()

    def reset(self) -> None:
        self._t: float | None = None
        self._primed = False  # whether _q and _R hold a previous reading
        self._keep[:] = 0.0
        self._cmd_at_freeze: np.ndarray | None = None
        self.reasons: list[str] = []

    def _clean(self, sensors, q_cmd_prev):
        """The readings themselves if every check passes (the common case, one compiled
        kernel: ``walking_control.safety_kernels.readings_clean``; a stuck encoder drifts
        away from its command, so every joint within ``stuck_motion`` of its command
        cannot be one, else the full check keeps the stuck counters); None if any check
        fails or cannot be run (then ``check`` looks closer)."""
        prev_t = self._t
        if not self._primed:
            return None
        try:
            t = float(sensors.t)
            q = sensors.q
            R = sensors.imu_rotation
            g = sensors.imu_gyro
            fR, fL = sensors.ft_right, sensors.ft_left
            dq, qc = sensors.dq, q_cmd_prev
            # float64 arrays of the right shapes only (the kernel indexes them unchecked);
            # another float64 dtype object than numpy's own takes the full check
            nd, nq, f8 = np.ndarray, self._shape_q, _F8
            if not (
                type(q) is nd
                and type(dq) is nd
                and type(qc) is nd
                and type(R) is nd
                and type(g) is nd
                and type(fR) is nd
                and type(fL) is nd
                and q.dtype is f8
                and dq.dtype is f8
                and qc.dtype is f8
                and R.dtype is f8
                and g.dtype is f8
                and fR.dtype is f8
                and fL.dtype is f8
                and q.shape == dq.shape == qc.shape == nq
                and R.shape == (3, 3)
                and g.shape == (3,)
                and fR.shape == fL.shape == (6,)
            ):
                return None
        except (TypeError, ValueError, AttributeError):
            return None
        if not readings_clean(t, prev_t, q, dq, qc, g, R, fR, fL, self._consts, self._keep):
            return None
        self._t = t
        self.reasons = []
        return sensors

    def _shape_error(self, sensors) -> str | None:
        for name, shape in (
            ("q", (self.nj,)),
            ("dq", (self.nj,)),
            ("imu_rotation", (3, 3)),
            ("imu_gyro", (3,)),
            ("ft_right", (6,)),
            ("ft_left", (6,)),
        ):
            try:
                a = np.asarray(getattr(sensors, name), dtype=float)
            except (TypeError, ValueError, AttributeError):
                return f"sensor field {name!r} is missing or not numeric"
            if a.shape != shape:
                return f"sensor field {name!r} has shape {a.shape}, expected {shape}"
        return None

    def check(self, sensors: SensorReadings, q_cmd_prev) -> tuple:
        """(readings to use, flags): rejected channels replaced (module docstring);
        flags is a bit mask of ``FLAGS``. Malformed readings (wrong shapes: a wiring bug,
        not a sensor fault) raise ``ValueError``. q_cmd_prev: the joint command (nj,) of
        the previous tick (rad), the encoders' substitute."""
        fast = self._clean(sensors, q_cmd_prev)
        if fast is not None:
            return fast, 0
        err = self._shape_error(sensors)
        if err is not None:
            raise ValueError(err)
        cfg = self.config
        dt = self.dt
        flags = 0
        reasons = []
        q_cmd = np.asarray(q_cmd_prev, dtype=float)

        t = sensors.t
        try:
            t = float(t)
        except (TypeError, ValueError):
            t = math.nan
        if not math.isfinite(t) or (self._t is not None and t <= self._t):
            flags |= FLAGS["time"]
            reasons.append(f"time {sensors.t!r} not after the previous reading")
            t = (self._t if self._t is not None else 0.0) + dt
            stale = True
        else:
            stale = False

        # encoders
        primed = self._primed
        q = np.array(sensors.q, dtype=float)
        if stale and primed:
            q = self._q.copy()
        bad = ~np.isfinite(q)
        with np.errstate(invalid="ignore"):
            bad |= (q < self._lo) | (q > self._hi)
        if primed and not stale:
            same = q == self._q
            self._same[:] = np.where(same, self._same + 1.0, 0.0)
            if self._cmd_at_freeze is None:
                self._cmd_at_freeze = q_cmd.copy()
            self._cmd_at_freeze = np.where(self._same == 1, q_cmd, self._cmd_at_freeze)
            stuck = (self._same >= cfg.stuck_ticks) & (np.abs(q_cmd - self._cmd_at_freeze) >= cfg.stuck_motion)
            bad |= stuck
        if bad.any():
            flags |= FLAGS["encoders"]
            idx = np.flatnonzero(bad)
            reasons.append(f"encoder(s) {idx.tolist()} rejected")
            q = np.where(bad, q_cmd, q)
        # the stuck test compares raw readings
        raw_q = np.asarray(sensors.q, dtype=float)
        self._q[:] = raw_q if np.isfinite(raw_q).all() else np.where(np.isfinite(raw_q), raw_q, q)

        dq = np.array(sensors.dq, dtype=float)
        bad = ~np.isfinite(dq)
        with np.errstate(invalid="ignore"):
            bad |= np.abs(dq) > self._vmax
        if bad.any():
            flags |= FLAGS["joint_rates"]
            reasons.append("joint rate(s) rejected")
            dq = np.where(bad, 0.0, dq)

        gyro = np.array(sensors.imu_gyro, dtype=float)
        if not (np.isfinite(gyro).all() and float(np.linalg.norm(gyro)) <= cfg.gyro_max) or stale:
            flags |= FLAGS["gyro"]
            reasons.append("gyro rejected")
            gyro = self._gyro.copy()
        self._gyro[:] = gyro  # private: the clean kernel writes into it

        R = np.array(sensors.imu_rotation, dtype=float)
        ok = bool(np.isfinite(R).all()) and not stale
        if ok:
            ok = float(np.abs(R.T @ R - np.eye(3)).max()) <= 1e-3
        if ok and primed:
            c = (float(np.trace(self._R.T @ R)) - 1.0) / 2.0
            angle = math.acos(min(1.0, max(-1.0, c)))
            ok = angle <= float(np.linalg.norm(gyro)) * dt + cfg.imu_jump
        if not ok and primed:
            flags |= FLAGS["imu"]
            reasons.append("IMU orientation rejected")
            R = self._R @ rotvec_matrix(gyro * dt)  # the gyro integrated over the tick
        elif not ok:  # nothing to bridge with yet: the first reading must be sound
            flags |= FLAGS["imu"]
            reasons.append("IMU orientation rejected (no previous reading: identity)")
            R = np.eye(3)
        self._R[:] = R  # private: the clean kernel writes into it

        fts = []
        for i, name in enumerate(("ft_right", "ft_left")):
            w = np.array(getattr(sensors, name), dtype=float)
            good = _finite6(w) and not stale
            if good:
                good = float(np.linalg.norm(w[:3])) <= self._fmax and w[2] >= -cfg.pull_max
            if not good:
                flags |= FLAGS[name]
                reasons.append(f"{name} rejected")
                w = self._ft[i].copy()
            self._ft[i] = w
            fts.append(w)

        self._t = t
        self._primed = True
        self.reasons = reasons
        return SensorReadings(t=t, q=q, dq=dq, imu_rotation=R, imu_gyro=gyro, ft_right=fts[0], ft_left=fts[1]), flags


def __getattr__(name: str):
    """``Supervisor`` and ``MODES`` live in ``walking_control.supervisor`` (which imports
    this module); reached from here on first use."""
    if name in ("Supervisor", "MODES"):
        from walking_control import supervisor

        return getattr(supervisor, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
