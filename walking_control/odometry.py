"""Leg odometry: where the feet really are (docs/stabilizer.md §1).

The observer (``walking_control.observer``) assumes that a foot carrying load does not
move, and places the floating base so that the loaded soles sit at their *anchors*. The
paper anchors each stance foot at its planned footstep; when a foot lands off its plan
(a stone pushes it aside, the sole rolls on a stone, the joints flex), the estimate then
drifts with every landing error. Here the anchors come from the robot's own kinematics:

- **Touchdown** of a foot is detected from its measured normal force F_z with
  hysteresis — "in contact" from ``fz_on`` up, "off" below ``fz_off`` — *and* the plan:
  only a foot that is swinging and past ``touchdown_window`` of its swing (or whose swing
  is over and which is waiting for the ground) can touch down. A force bump in the first
  part of a swing (the toe scuffing a stone) is not a landing.
- At touchdown of foot b the observer re-derives b's anchor through the chain of the
  foot(s) already carrying load and the IMU: ``p_b = a_a + (o_b − o_a)``, with o the
  sole positions of the forward kinematics of the encoders at the IMU's base
  orientation, and the yaw ``ψ_b = ψ_a + yaw(R_aᵀ R_b)`` (a relative yaw, so a drift of
  the IMU's yaw does not enter) — ``Observer.update(..., relocate=b)``.
- The anchor (x, y, z, yaw) is then held while the foot carries load. On the plan's clock
  (the offline pattern), a foot on the ground that loses its contact and finds it again
  (it bounced, or the admittance lifted it while it carried little) is anchored anew, the
  same way, where it came down (``Controller._observe``).

``LegOdometry`` keeps the anchors and the contact states; it never sees the ground
truth. The initial anchors are the plan's initial footprints (the robot starts standing
where the plan says). Each touchdown is recorded as a ``Landing`` (measured anchor
against the planned footstep) for the logs and metrics.

Public API
----------
- ``OdometryConfig(fz_on, fz_off, touchdown_window)``
- ``Landing`` (side, t, step index, measured pose, planned pose, early/late)
- ``LegOdometry(config, initial_right, initial_left)``: ``contact(fz_R, fz_L)``,
  ``touchdown(side, swing_side, swing_progress)``, ``set_anchor``, ``anchors``
  (``anchor_points``: the same as arrays), ``anchor(side)``, ``landings``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["OdometryConfig", "Landing", "LegOdometry"]

ANCHORS = ("measured", "plan")


@dataclass
class OdometryConfig:
    """Touchdown detection.

    fz_on: normal force (N) above which a foot is in contact (touchdown threshold);
        well above the F/T noise (0.5 N rms) and below the ~35 N that the force
        distribution gives a landing foot 0.1 s into a 2 s double support.
    fz_off: normal force (N) below which a foot in contact is off the ground again
        (hysteresis: fz_off < fz_on).
    touchdown_window: fraction of the swing (0..1) from which a contact counts as a
        landing; earlier force bumps are ignored.
    anchors: "measured" — leg odometry (this module); "plan" — the paper: each foot is
        anchored at its planned footstep (the pattern's foot reference).
    swing_target: how a swing foot's whole-body target reaches its planned world pose
        (online pattern only, ``Controller._command_world``): "body" — relative to where
        the body really is (the offset of the commanded floating base against the
        estimated one is carried over); "world" — the target itself, in the command's world.
    """

    fz_on: float = 25.0
    fz_off: float = 10.0
    touchdown_window: float = 0.5
    anchors: str = "measured"
    swing_target: str = "body"

    def __post_init__(self) -> None:
        if self.anchors not in ANCHORS:
            raise ValueError(f"odometry.anchors must be one of {ANCHORS}, got {self.anchors!r}")
        for name in ("fz_on", "fz_off"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"odometry.{name} must be a positive force in N, got {v!r}")
        if not self.fz_off < self.fz_on:
            raise ValueError(
                f"odometry.fz_off ({self.fz_off} N) must be below odometry.fz_on "
                f"({self.fz_on} N): that is the hysteresis"
            )
        w = self.touchdown_window
        if not (isinstance(w, (int, float)) and math.isfinite(w) and 0.0 <= w < 1.0):
            raise ValueError(f"odometry.touchdown_window must be in [0, 1), got {w!r}")
        if self.swing_target not in ("body", "world"):
            raise ValueError(f"odometry.swing_target must be 'body' or 'world', got {self.swing_target!r}")


@dataclass
class Landing:
    """One detected touchdown: the measured anchor against the planned footstep.

    side: "right"/"left"; t: detection time (s); step: index of the footstep in the plan
    (0-based); measured: (x, y, z, yaw) of the anchor (m, rad); planned: (x, y, yaw) of
    the planned footstep; timing: "early" (before the planned end of the swing), "late"
    (after it) or "on_time" (within one tick); delay: t − planned touchdown time (s).
    """

    side: str
    t: float
    step: int
    measured: tuple
    planned: tuple
    timing: str
    delay: float

    @property
    def error_xy(self) -> float:
        """Horizontal distance measured − planned (m)."""
        return math.hypot(self.measured[0] - self.planned[0], self.measured[1] - self.planned[1])

    @property
    def error_yaw(self) -> float:
        """Yaw measured − planned, wrapped to (−π, π] (rad)."""
        d = self.measured[3] - self.planned[2]
        return (d + math.pi) % (2.0 * math.pi) - math.pi

    def to_dict(self) -> dict:
        return {
            "side": self.side,
            "t": self.t,
            "step": self.step,
            "measured": list(self.measured),
            "planned": list(self.planned),
            "timing": self.timing,
            "delay_s": self.delay,
            "error_xy_m": self.error_xy,
            "error_yaw_rad": self.error_yaw,
        }


@dataclass
class LegOdometry:
    """Anchors and contact states of both feet (see module docstring).

    initial_right / initial_left: (x, y, yaw) of the initial footprints (the plan's),
    z = 0 (m, rad).
    """

    config: OdometryConfig
    initial_right: tuple
    initial_left: tuple
    landings: list = field(default_factory=list)

    def __post_init__(self) -> None:
        r, l = self.initial_right, self.initial_left
        self._anchor = {
            "right": [float(r[0]), float(r[1]), 0.0, float(r[2])],
            "left": [float(l[0]), float(l[1]), 0.0, float(l[2])],
        }
        self._contact = {"right": True, "left": True}
        self._points = {side: self._point(side) for side in self._anchor}

    # ------------------------------------------------------------ contact
    def contact(self, fz_right: float, fz_left: float) -> tuple:
        """Update the hysteresis contact states from the measured F_z (N); returns
        (contact_R, contact_L). A non-finite force leaves that foot's state unchanged."""
        cfg, c = self.config, self._contact
        r, l = c["right"], c["left"]
        if math.isfinite(fz_right):
            r = fz_right >= cfg.fz_off if r else fz_right >= cfg.fz_on
        if math.isfinite(fz_left):
            l = fz_left >= cfg.fz_off if l else fz_left >= cfg.fz_on
        c["right"], c["left"] = r, l
        return r, l

    def in_contact(self, side: str) -> bool:
        return self._contact[side]

    def touchdown(self, side: str, swing_side, swing_progress) -> bool:
        """Whether ``side`` lands now: it is the plan's swing foot, its swing is at least
        ``touchdown_window`` done (``swing_progress`` ≥ it; > 1 while waiting for the
        ground) and its contact state (``contact``) is on."""
        return (
            swing_side == side
            and swing_progress is not None
            and swing_progress >= self.config.touchdown_window
            and self._contact[side]
        )

    # ------------------------------------------------------------ anchors
    def anchor(self, side: str) -> tuple:
        """(x, y, z, yaw) of a foot's anchor (m, rad)."""
        return tuple(self._anchor[side])

    @property
    def anchors(self) -> tuple:
        """((x, y, z) right, (x, y, z) left): the positions the observer anchors at."""
        a, b = self._anchor["right"], self._anchor["left"]
        return (a[0], a[1], a[2]), (b[0], b[1], b[2])

    @property
    def anchor_points(self) -> tuple:
        """``anchors`` as two read-only float arrays (3,) (new ones at each ``set_anchor``)."""
        return self._points["right"], self._points["left"]

    def _point(self, side: str) -> np.ndarray:
        p = np.array(self._anchor[side][:3])
        p.flags.writeable = False
        return p

    def set_anchor(self, side: str, pose) -> None:
        """Hold a foot at ``pose`` = (x, y, z, yaw) (m, rad) from now on."""
        vals = [float(v) for v in pose]
        if len(vals) != 4 or not all(map(math.isfinite, vals)):
            raise ValueError(f"an anchor is 4 finite numbers (x, y, z, yaw), got {pose!r}")
        self._anchor[side] = vals
        self._points[side] = self._point(side)

    def record(self, landing: Landing) -> None:
        self.landings.append(landing)
