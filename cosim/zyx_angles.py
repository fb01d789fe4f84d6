"""Z-Y-X (yaw, pitch, roll) angles of the simulated robot's floating base:
``R = Rz(yaw) Ry(pitch) Rx(roll)``, its inverse, its quaternion and the map from
the angles' rates to the angular velocity (all angles in rad)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rotation_zyx", "zyx_from_rotation", "quaternion_zyx", "angular_rate_map"]


def rotation_zyx(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` (3, 3)."""
    cz, sz = math.cos(yaw), math.sin(yaw)
    cy, sy = math.cos(pitch), math.sin(pitch)
    cx, sx = math.cos(roll), math.sin(roll)
    return np.array(
        [
            cz * cy,
            cz * sy * sx - sz * cx,
            cz * sy * cx + sz * sx,
            sz * cy,
            sz * sy * sx + cz * cx,
            sz * sy * cx - cz * sx,
            -sy,
            cy * sx,
            cy * cx,
        ]
    ).reshape(3, 3)


def zyx_from_rotation(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rotation_zyx`: ``(yaw, pitch, roll)`` [rad]."""
    return np.array(
        [np.arctan2(R[1, 0], R[0, 0]), -np.arcsin(np.clip(R[2, 0], -1.0, 1.0)), np.arctan2(R[2, 1], R[2, 2])]
    )


def quaternion_zyx(yaw: float, pitch: float, roll: float) -> list:
    """Unit quaternion ``[x, y, z, w]`` of ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    return [
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ]


def angular_rate_map(yaw: float, pitch: float) -> np.ndarray:
    """``E`` with ``omega_W = E @ (dyaw, dpitch, droll)`` for Z-Y-X angles (3, 3)."""
    cz, sz = math.cos(yaw), math.sin(yaw)
    cy, sy = math.cos(pitch), math.sin(pitch)
    return np.array([0.0, -sz, cz * cy, 0.0, cz, sz * cy, 1.0, 0.0, -sy]).reshape(3, 3)
