"""Leg reach of a walking plan: whether every foot reference stays within thigh + shank
of its hip (``LegReach.check``).

The hip-pitch joint is placed from the COM reference (at the plan's COM height) and
the half-sitting hip/COM offset, yawed with the feet's mean yaw; the ankle sits
``ankle_above_sole`` above the sole reference. The plan is rejected (``ValueError``)
when an ankle is farther than thigh + shank − ``margin`` from its hip at any of the
samples ``period`` apart.
"""

from __future__ import annotations

import math

import numpy as np

from sole_fem.geometry import rot_z
from walking_control.wbc import mean_yaw

__all__ = ["LegReach"]


class LegReach:
    """Leg lengths and hip offsets of a Pinocchio model (frames ``R_HIP_P`` … ``l_sole``);
    q_hs: the half-sitting configuration; margin (m), period (s): see the module docstring."""

    def __init__(self, model, q_hs, margin: float, period: float):
        import pinocchio as pin

        self.margin, self.period = float(margin), float(period)
        m = model
        d = m.createData()
        pin.framesForwardKinematics(m, d, pin.neutral(m))

        def P(n):
            return d.oMf[m.getFrameId(n)].translation.copy()

        self.leg_length = {}
        self.ankle_above_sole = {}
        for side, s in (("right", "R"), ("left", "L")):
            hip, knee, ankle = P(f"{s}_HIP_P"), P(f"{s}_KNEE_P"), P(f"{s}_ANKLE_P")
            self.leg_length[side] = float(np.linalg.norm(hip - knee) + np.linalg.norm(knee - ankle))
            self.ankle_above_sole[side] = float(ankle[2] - P(f"{s[0].lower()}_sole")[2])
        pin.framesForwardKinematics(m, d, q_hs)
        com = pin.centerOfMass(m, d, q_hs)
        self.hip_from_com = {side: P(f"{s}_HIP_P") - com for side, s in (("right", "R"), ("left", "L"))}

    def check(self, pattern, duration: float, com_height: float) -> None:
        """Raise ``ValueError`` if the pattern (``sample(t)`` with ``com``, ``foot_right``,
        ``foot_left``) asks a leg to reach farther than it can over [0, duration] s."""
        n = int(math.ceil(duration / self.period)) + 1
        for k in range(n):
            t = min(k * self.period, duration)
            s = pattern.sample(t)
            yaw = mean_yaw(s.foot_right[3], s.foot_left[3])
            Rz = rot_z(yaw)
            com = np.array([s.com[0], s.com[1], com_height])
            for side, foot in (("right", s.foot_right), ("left", s.foot_left)):
                hip = com + Rz @ self.hip_from_com[side]
                ankle = np.array([foot[0], foot[1], foot[2] + self.ankle_above_sole[side]])
                dist = float(np.linalg.norm(hip - ankle))
                reach = self.leg_length[side] - self.margin
                if dist > reach:
                    raise ValueError(
                        f"the plan is beyond leg reach: at t = {t:.2f} s the {side} ankle would be "
                        f"{dist:.3f} m from its hip, more than thigh + shank - margin = {reach:.3f} m "
                        "(shorten the steps or lower the COM height)"
                    )
