"""The simulated robot's sensors, read at the controller's rate (200 Hz).

- joint encoders: the 34 joint angles and velocities (``JOINT_NAMES`` order);
- a 6-axis force/torque sensor in each ankle (``r_ankle_ft`` / ``l_ankle_ft``):
  the wrench the foot receives from the sole — the contact wrench of the sole
  model, which the massless sole passes on to the foot unchanged — reduced to the
  sensor frame origin and expressed in the sensor frame (aligned with the foot):
  ``f_s = R_W_s^T f``, ``tau_s = R_W_s^T (tau_sole + (p_sole - p_s) x f)`` with
  ``(f, tau_sole)`` the wrench at the sole frame origin in world axes;
- a pelvis IMU (``pelvis_imu`` frame): orientation ``R_W_imu`` and angular
  velocity in the IMU frame.

Noise (:class:`SensorNoise`, all seeded through one ``numpy.random.Generator``):
white Gaussian noise with the standard deviations below on every reading, plus
constant biases. Defaults are small, realistic figures for an HRP-4-class robot:

=====================  ==========  ===============================================
encoder angle          2e-5 rad    17-bit absolute encoders on the joint side
encoder velocity       2e-3 rad/s  finite differences of such encoders at 200 Hz
IMU orientation        1e-3 rad    attitude filter jitter (per axis, small angle)
IMU gyro               2e-3 rad/s  MEMS gyro at 200 Hz; bias default 0
F/T force              0.5 N       ~0.2 % of a 200 N range, per axis
F/T torque             0.02 N·m    per axis
=====================  ==========  ===============================================

``SensorNoise.none()`` turns everything off; ``make_noise("default" | "none",
**overrides)`` builds one by name.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from sole_fem.geometry import rotvec_matrix
from walking_control.sensors import SensorReadings


def _vec3(name, v):
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers, got {v!r}")
    return tuple(float(x) for x in a)


@dataclass
class SensorNoise:
    """Standard deviations (``*_std``) and constant biases (``*_bias``) of the
    simulated sensors, SI units (rad, rad/s, N, N·m). Biases of the F/T sensors
    apply to both feet; ``imu_orientation_bias`` is a small rotation vector
    (world axes) applied to ``R_W_imu``."""

    encoder_std: float = 2e-5
    encoder_velocity_std: float = 2e-3
    imu_orientation_std: float = 1e-3
    imu_gyro_std: float = 2e-3
    ft_force_std: float = 0.5
    ft_torque_std: float = 0.02
    encoder_bias: float = 0.0
    imu_orientation_bias: tuple = (0.0, 0.0, 0.0)
    imu_gyro_bias: tuple = (0.0, 0.0, 0.0)
    ft_force_bias: tuple = (0.0, 0.0, 0.0)
    ft_torque_bias: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name.endswith("_std"):
                if not (np.isfinite(v) and v >= 0):
                    raise ValueError(f"noise {f.name} must be a standard deviation >= 0, got {v!r}")
                setattr(self, f.name, float(v))
            elif f.name == "encoder_bias":
                if not np.isfinite(v):
                    raise ValueError(f"noise encoder_bias must be finite (rad), got {v!r}")
                setattr(self, f.name, float(v))
            else:
                setattr(self, f.name, _vec3(f"noise {f.name}", v))

    @classmethod
    def none(cls) -> SensorNoise:
        """No noise, no bias."""
        zero: dict[str, Any] = {
            f.name: (0.0 if f.name.endswith("_std") or f.name == "encoder_bias" else (0.0, 0.0, 0.0))
            for f in fields(cls)
        }
        return cls(**zero)


def make_noise(preset: str = "default", **overrides) -> SensorNoise:
    """``preset`` "default" (the documented defaults) or "none", then overrides."""
    if preset == "default":
        base = SensorNoise()
    elif preset == "none":
        base = SensorNoise.none()
    else:
        raise ValueError(f"noise preset {preset!r} is unknown; allowed: default, none")
    names = {f.name for f in fields(SensorNoise)}
    bad = sorted(set(overrides) - names)
    if bad:
        raise ValueError(f"unknown noise option(s) {bad}; allowed: {', '.join(sorted(names))}")
    return replace(base, **overrides)


@dataclass
class SimulatedSensors:
    """Turns the simulator's state into :class:`SensorReadings` (see module docstring).

    ``noise``: a :class:`SensorNoise` or None (no noise); ``seed``: integer seed.
    """

    noise: SensorNoise | None = None
    seed: int = 0
    rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self):
        if self.noise is not None and not isinstance(self.noise, SensorNoise):
            raise ValueError(f"noise must be a SensorNoise or None, got {type(self.noise).__name__}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        self.rng = np.random.default_rng(int(self.seed))

    def read(
        self,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        R_W_imu: np.ndarray,
        omega_W_imu: np.ndarray,
        ft_frames: list,
        sole_frames: list,
        sole_wrenches: np.ndarray,
    ) -> SensorReadings:
        """One reading.

        q, dq: true joint angles / velocities (34,); R_W_imu (3, 3); omega_W_imu (3,)
        world angular velocity of the IMU frame; ft_frames / sole_frames: per foot
        (right, left) ``(R_W, p_W)`` of the F/T sensor and sole frames;
        sole_wrenches: (2, 6) contact wrench on each foot at its sole frame origin,
        world axes.
        """
        ft = []
        for (R_s, p_s), (_, p_sole), w in zip(ft_frames, sole_frames, sole_wrenches):
            fx, fy, fz = w[0], w[1], w[2]
            dx, dy, dz = (p_sole - p_s).tolist()
            wt = np.array(
                [fx, fy, fz, w[3] + dy * fz - dz * fy, w[4] + dz * fx - dx * fz, w[5] + dx * fy - dy * fx]
            ).reshape(2, 3)
            ft.append((wt @ R_s).ravel())  # rows: R_s^T f, R_s^T tau
        R_imu = np.array(R_W_imu, dtype=float)
        gyro = R_imu.T @ np.asarray(omega_W_imu, dtype=float)
        q = np.array(q, dtype=float)
        dq = np.array(dq, dtype=float)
        nz = self.noise
        if nz is not None:
            g = self.rng.standard_normal
            q += nz.encoder_bias + nz.encoder_std * g(q.shape)
            dq += nz.encoder_velocity_std * g(dq.shape)
            dR = rotvec_matrix(np.asarray(nz.imu_orientation_bias) + nz.imu_orientation_std * g(3))
            R_imu = dR @ R_imu
            gyro = gyro + np.asarray(nz.imu_gyro_bias) + nz.imu_gyro_std * g(3)
            bias = np.concatenate([nz.ft_force_bias, nz.ft_torque_bias])
            std = np.repeat([nz.ft_force_std, nz.ft_torque_std], 3)
            ft = [w + bias + std * g(6) for w in ft]
        return SensorReadings(t=float(t), q=q, dq=dq, imu_rotation=R_imu, imu_gyro=gyro, ft_right=ft[0], ft_left=ft[1])
