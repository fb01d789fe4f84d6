"""Rigid-body kinematics of the sole frame: Euler parameters and row-wise vector
algebra on (k, 3) arrays."""

from __future__ import annotations

import numpy as np


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a × b for (k, 3) arrays (b may be (3,)); faster than np.cross."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def skew_rows(r: np.ndarray) -> np.ndarray:
    """(k, 3, 3) skew matrices [r]× of rows r (k, 3)."""
    S = np.zeros((len(r), 3, 3))
    S[:, 0, 1], S[:, 0, 2] = -r[:, 2], r[:, 1]
    S[:, 1, 0], S[:, 1, 2] = r[:, 2], -r[:, 0]
    S[:, 2, 0], S[:, 2, 1] = -r[:, 1], r[:, 0]
    return S


def ep_rotation(ep: np.ndarray) -> np.ndarray:
    """Rotation matrix of Euler parameters (e0, e1, e2, e3) (not renormalised)."""
    e0, e1, e2, e3 = ep
    return np.array(
        [
            [1 - 2 * (e2 * e2 + e3 * e3), 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)],
            [2 * (e1 * e2 + e0 * e3), 1 - 2 * (e1 * e1 + e3 * e3), 2 * (e2 * e3 - e0 * e1)],
            [2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), 1 - 2 * (e1 * e1 + e2 * e2)],
        ]
    )


def ep_glocal(ep: np.ndarray) -> np.ndarray:
    """G_local (3×4): body-frame angular velocity ω_local = G_local · ė."""
    e0, e1, e2, e3 = ep
    return 2.0 * np.array([[-e1, e0, e3, -e2], [-e2, -e3, e0, e1], [-e3, e2, -e1, e0]])
