"""What the robot's sensors report to the controller, once per 5 ms tick.

This is the only channel from the (real or simulated) robot into
``walking_control``: nothing else of the plant's state may be read.

Conventions (see ``docs/layout.md``):

- Joint vectors are in the Pinocchio model's joint order
  (``walking_control.robot_table.JOINT_NAMES``), radians and rad/s.
- ``imu_rotation`` is ``R_W_imu``: the orientation of the pelvis IMU frame in the
  world frame W (z up). ``imu_gyro`` is the angular velocity of that frame,
  expressed in the IMU frame, rad/s.
- ``ft_right`` / ``ft_left`` are 6-vectors ``[f_x, f_y, f_z, tau_x, tau_y, tau_z]``
  (N, N·m): the wrench that the foot receives from the sole/ground, reduced to the
  origin of the ankle force/torque-sensor frame (``r_ankle_ft`` / ``l_ankle_ft``)
  and expressed in that frame (which is aligned with the foot).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SensorReadings:
    """One tick of sensor data (see module docstring for frames and units)."""

    t: float
    q: np.ndarray
    dq: np.ndarray
    imu_rotation: np.ndarray
    imu_gyro: np.ndarray
    ft_right: np.ndarray
    ft_left: np.ndarray

    def validate(self, n_joints: int) -> None:
        """Raise ``ValueError`` naming the first malformed or non-finite field."""
        shapes = {
            "q": (n_joints,),
            "dq": (n_joints,),
            "imu_rotation": (3, 3),
            "imu_gyro": (3,),
            "ft_right": (6,),
            "ft_left": (6,),
        }
        if not np.isfinite(self.t):
            raise ValueError(f"sensor time t is not finite ({self.t!r})")
        for name, shape in shapes.items():
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != shape:
                raise ValueError(f"sensor field {name!r} has shape {value.shape}, expected {shape}")
            bad = ~np.isfinite(value)
            if bad.any():
                idx = np.argwhere(bad)[0].tolist()
                raise ValueError(
                    f"sensor field {name!r} has a non-finite value at index {idx}: "
                    "every sensor value must be a finite number"
                )
