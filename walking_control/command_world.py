"""Feet targets of the whole-body QP: the reference pose composed with the sole offset
(``foot_target``; both feet in one kernel call: ``feet_matrices``), moved into the
*command world* with the online pattern (``CommandWorld``: ``targets`` of given
matrices, or ``feet`` of the references and offsets in one kernel call).

The robot is position controlled: the whole-body QP integrates its own commanded
configuration, whose stance foot is where the *command* put it (its reference and
its admittance offset), not where the foot really is. Each foot's target is
X_cmd_i = H_i · X_ref_i: on the ground H_i is held — set at touchdown so that
the landed foot's command does not jump (H = X_cmd(before) · X_ref(anchor)⁻¹);
over a swing it moves (quintic in the swing's progress) from its value at
lift-off to the offset of the command against the estimate at the body,
M = B_cmd · B_act⁻¹ (the QP's commanded floating base against the observer's,
low-passed over 50 ms), so that the swing leg — which follows its command —
puts the foot at its planned *world* pose relative to where the body really is
(``odometry.swing_target = "body"``; "world" ends the swing at H = identity).
"""

from __future__ import annotations

import math

import numpy as np

from sole_fem.gait import SIDES
from walking_control.pose_kernels import compose, feet_targets, foot_pose
from walking_control.swing import quintic

__all__ = ["CommandWorld", "feet_matrices", "foot_matrix", "foot_target"]

_NO_OFFSET = np.zeros(6)
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_NO_H = np.zeros((2, 4, 4))
_F8 = np.dtype(np.float64)


def foot_matrix(foot, offset) -> np.ndarray:
    """Sole-frame target: reference (x, y, z, yaw) composed with a sole-frame offset
    δ = [p, θ] (m, rad; None: no offset): X = (R_z(yaw), p_ref) · (exp(θ), p), i.e.
    p_W = p_ref + R_z(yaw) p, R_W = R_z(yaw) exp(θ) (``pose_kernels.foot_pose``), as a
    (4, 4) homogeneous matrix."""
    f = np.asarray(foot, dtype=float)
    d = _NO_OFFSET if offset is None else np.asarray(offset, dtype=float)
    if f.shape != (4,) or d.shape != (6,):
        raise ValueError(f"foot_target needs a (4,) foot pose and a (6,) offset, got {f.shape} and {d.shape}")
    out = np.empty((4, 4))
    foot_pose(f, d, out[:3])
    out[3] = _LAST_ROW
    return out


def feet_matrices(foot_R, foot_L, off_R, off_L, H=_NO_H, mask: int = 0) -> tuple:
    """(X_R, X_L): ``foot_matrix`` of both feet in one kernel call
    (``pose_kernels.feet_targets``), foot i's left-multiplied by H[i] ((2, 4, 4)) when bit
    i of mask is set; views of one new (2, 4, 4) array. Inputs other than float (4,)
    references and (6,) offsets (or None) go through ``foot_matrix``."""
    d_R = _NO_OFFSET if off_R is None else off_R
    d_L = _NO_OFFSET if off_L is None else off_L
    nd = np.ndarray
    if not (
        type(foot_R) is nd
        and type(foot_L) is nd
        and type(d_R) is nd
        and type(d_L) is nd
        and foot_R.dtype == foot_L.dtype == d_R.dtype == d_L.dtype == _F8
        and foot_R.shape == foot_L.shape == (4,)
        and d_R.shape == d_L.shape == (6,)
    ):
        return _times_H([foot_matrix(foot_R, off_R), foot_matrix(foot_L, off_L)], H, mask)
    out = np.empty((2, 4, 4))
    feet_targets(foot_R, foot_L, d_R, d_L, H, mask, out)
    return out[0], out[1]


def _times_H(X: list, H, mask: int) -> tuple:
    """(X_R, X_L): X[i] (4, 4) left-multiplied by H[i] (``compose``) where bit i of mask
    is set, else X[i] itself."""
    for i in range(2):
        if mask & (1 << i):
            out = np.empty((4, 4))
            compose(H[i], X[i], out)
            X[i] = out
    return X[0], X[1]


def foot_target(pin, foot, offset):
    """``foot_matrix`` as a ``pinocchio.SE3`` (``pin``: the pinocchio module)."""
    return pin.SE3(foot_matrix(foot, offset))


class CommandWorld:
    """The command-world offsets H_i of both feet (see the module docstring).

    dt: control tick (s; the body offset M is low-passed over 50 ms); swing_target:
    ``odometry.swing_target`` ("body" or "world")."""

    def __init__(self, dt: float, swing_target: str):
        import pinocchio as pin

        self._pin = pin
        self.swing_target = swing_target
        self._H = [pin.SE3.Identity(), pin.SE3.Identity()]
        self._H4 = np.zeros((2, 4, 4))  # their (4, 4) matrices (set with them once not the identity)
        self._H_identity = [True, True]  # skip the product while H is still the identity
        self._H_liftoff = [pin.SE3.Identity(), pin.SE3.Identity()]
        self._X_cmd: list = [None, None]  # the last commands (4, 4)
        self._swinging = [False, False]
        self._M = None
        self._m_alpha = 1.0 - math.exp(-dt / 0.05)

    def targets(self, X_R, X_L, side, progress, base_cmd, base_est, touchdown: int):
        """(X_cmd_R, X_cmd_L), (4, 4) homogeneous matrices, from the feet targets X_R, X_L
        (plan world; (4, 4) matrices or ``pinocchio.SE3``).

        side, progress: the pattern's swing (``OnlinePattern.swing()``; None in double
        support); base_cmd, base_est: the commanded and the estimated floating base
        (x, y, z, quaternion xyzw); touchdown: 0, or 1 / 2 when the right / left foot
        landed this tick."""
        pin = self._pin
        X = [
            X_R.homogeneous if isinstance(X_R, pin.SE3) else np.asarray(X_R, dtype=float),
            X_L.homogeneous if isinstance(X_L, pin.SE3) else np.asarray(X_L, dtype=float),
        ]
        self._advance(side, progress, base_cmd, base_est, touchdown, X)
        X_R, X_L = _times_H(X, self._H4, self._mask())
        self._X_cmd = [X_R, X_L]
        return X_R, X_L

    def feet(self, foot_R, foot_L, off_R, off_L, side, progress, base_cmd, base_est, touchdown: int):
        """``targets(foot_matrix(foot_R, off_R), foot_matrix(foot_L, off_L), ...)`` with
        the feet's matrices and their products by H in one kernel call
        (``feet_matrices``)."""
        X = [foot_matrix(foot_R, off_R), foot_matrix(foot_L, off_L)] if touchdown else None
        self._advance(side, progress, base_cmd, base_est, touchdown, X)
        X_R, X_L = feet_matrices(foot_R, foot_L, off_R, off_L, self._H4, self._mask())
        self._X_cmd = [X_R, X_L]
        return X_R, X_L

    def _mask(self) -> int:
        """Bit i set where foot i's H is not the identity (its product is taken)."""
        return (0 if self._H_identity[0] else 1) | (0 if self._H_identity[1] else 2)

    def _advance(self, side, progress, base_cmd, base_est, touchdown: int, X) -> None:
        """This tick's H_i (``targets``): X, the feet targets before H, is read at a
        touchdown only."""
        if side is None and not touchdown:  # double support, nothing landed: H is held
            self._M = None
            self._swinging[0] = self._swinging[1] = False
            return
        pin = self._pin
        if side is not None and self.swing_target == "body":
            # command world against the estimated world at the body: M = B_cmd · B_act⁻¹,
            # low-passed over the swing (the IMU's orientation noise would shake the foot)
            M_now = pin.XYZQUATToSE3(base_cmd) * pin.XYZQUATToSE3(base_est).inverse()
            self._M = (
                M_now if self._M is None else self._M * pin.exp6(self._m_alpha * pin.log6(self._M.inverse() * M_now))
            )
        else:
            self._M = None  # restarts at the next lift-off
        for i, name in enumerate(SIDES):
            swinging = side == name
            if touchdown == i + 1 and self._X_cmd[i] is not None:
                self._H[i] = pin.SE3(self._X_cmd[i]) * pin.SE3(X[i]).inverse()
                self._H4[i] = self._H[i].homogeneous
                self._H_identity[i] = False
            if swinging and not self._swinging[i]:
                self._H_liftoff[i] = self._H[i]
            self._swinging[i] = swinging
            if swinging:
                M = self._M if self._M is not None else pin.SE3.Identity()
                s = quintic(progress)[0] if progress is not None else 0.0
                H0 = self._H_liftoff[i]
                self._H[i] = H0 * pin.exp6(s * pin.log6(H0.inverse() * M))
                self._H4[i] = self._H[i].homogeneous
                self._H_identity[i] = False
