"""Small rotation helpers shared by the packages (numpy only).

``skew`` / ``skew_rows``: cross-product matrices; ``rot_z``: rotation about z;
``rotvec_matrix``: the rotation of a rotation vector (Rodrigues' formula, as the
simulated sensors' noise uses it); ``rotation`` / ``rotation_minus_identity``: the
same map written without cancellation for tiny angles (the contact FEM's plate).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["skew", "skew_rows", "rot_z", "rotvec_matrix", "rotation", "rotation_minus_identity"]


def skew(v: np.ndarray | Sequence[float]) -> np.ndarray:
    """[v]× (3, 3): ``skew(v) @ u = v × u``."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def skew_rows(v: np.ndarray) -> np.ndarray:
    """(m, 3, 3) skew matrices of the rows of v (m, 3)."""
    S = np.zeros((len(v), 3, 3))
    S[:, 0, 1], S[:, 0, 2] = -v[:, 2], v[:, 1]
    S[:, 1, 0], S[:, 1, 2] = v[:, 2], -v[:, 0]
    S[:, 2, 0], S[:, 2, 1] = -v[:, 1], v[:, 0]
    return S


def rot_z(yaw: float) -> np.ndarray:
    """Rotation matrix (3, 3) about z by ``yaw`` rad."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotvec_matrix(r: ArrayLike) -> np.ndarray:
    """R = exp([r]×) of the rotation vector ``r`` (rad), Rodrigues' formula; the
    identity for ``|r| < 1e-15``."""
    th = float(np.linalg.norm(r))
    if th < 1e-15:
        return np.eye(3)
    K = skew(np.asarray(r, dtype=float) / th)
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * (K @ K)


def rotation(theta: ArrayLike) -> np.ndarray:
    """R = exp([θ]×) (Rodrigues), θ rotation vector (rad)."""
    return np.eye(3) + rotation_minus_identity(theta)


def rotation_minus_identity(theta: ArrayLike) -> np.ndarray:
    """R − I for R = exp([θ]×), computed without forming R (no cancellation for the
    tiny rotations of a stiff or lightly loaded sole)."""
    th = np.asarray(theta, float)
    a = float(np.linalg.norm(th))
    S = skew(th)
    if a < 1e-8:
        return S + 0.5 * S @ S
    return np.sin(a) / a * S + 2.0 * (np.sin(0.5 * a) / a) ** 2 * S @ S
