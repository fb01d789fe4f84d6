"""Touchdowns and foot anchors of one tick: the observer, the leg odometry and the
(online) pattern composed (``LandingTracker.observe``).

With anchors at the plan (the paper) each foot is anchored at its reference. With the
leg odometry (``odometry.anchors = "measured"``) a swing foot is anchored where it lands:
online, a swing ends at its detected touchdown (or when the wait for the ground
expires, or at its planned end while degraded); on the plan's clock (offline pattern)
a swing the plan ended before the foot was felt is anchored at the next tick, where the
kinematics put it, and a foot on the ground that lost its contact and found it again is
anchored anew where it came down. Each landing is recorded (``odometry.Landing``) with
its timing against the plan.
"""

from __future__ import annotations

import math

from sole_fem.gait import SIDES
from walking_control.odometry import Landing
from walking_control.sensors import SensorReadings

__all__ = ["LandingTracker"]


class LandingTracker:
    """plan: the ``FootstepPlan``; live: its ``OnlinePattern``; observer: ``Observer``;
    odometry: ``LegOdometry`` or None (anchors at the plan); online: whether the pattern
    replans at touchdowns; dt: the control tick (s)."""

    def __init__(self, plan, live, observer, odometry, online: bool, dt: float):
        self.plan, self.live, self.observer, self.odometry = plan, live, observer, odometry
        self.online, self.dt = bool(online), float(dt)
        self._pending = None  # a swing not yet felt landing (offline pattern)
        self._landed = 0  # footsteps landed so far
        self._landed_segment = None  # the swing segment whose touchdown was handled
        self._contact_odo = (True, True)  # the odometry's contact states at the last tick

    def planned_touchdown(self, k: int) -> float:
        """Planned landing time of footstep k on the plan's clock (s)."""
        p = self.plan
        return p.initial_hold + p.initial_dsp + (k + 1) * p.ssp + k * p.dsp

    def feet_now(self) -> dict:
        """side -> (x, y, z, yaw) of both anchors (measured), for the pattern."""
        return {"right": self.odometry.anchor("right"), "left": self.odometry.anchor("left")}

    def observe(self, sensors: SensorReadings, t: float, degraded: bool, checked: bool = False):
        """Observer + leg odometry + (online) pattern for this tick: (obs, ref, touchdown
        code); checked: the readings are ``SensorGuard.check``'s (``Observer.read``)."""
        live, odo = self.live, self.odometry
        if odo is None:  # the paper: each foot anchored at its reference
            ref = live.sample(t)
            return self.observer.update(sensors, ref.foot_right[:3], ref.foot_left[:3], checked=checked), ref, 0
        fzR, fzL = self.observer.read(sensors, checked)  # the tick's readings, completed by ``estimate``
        contact = odo.contact(fzR, fzL)
        side, progress = live.swing(t)
        if side is not None and live.segment is self._landed_segment:
            side = progress = None  # this swing has landed already (the plan's clock runs on)
        forced = side is not None and live.wait_expired(t)  # (a wait is always in a swing)
        # online, a swing ends at its detected touchdown; on the plan's clock the foot moves
        # on to its planned end, so it is anchored where it is when the swing ends (below)
        lands = (
            self.online
            and side is not None
            and (odo.touchdown(side, side, progress) or forced or (degraded and progress >= 1.0))
        )
        if side is None and self._pending is not None:
            # the plan's clock (offline pattern) ended the swing before the foot was felt:
            # anchor it now, where the kinematics put it
            side, lands, forced = self._pending, True, True
        self._pending = side if (side is not None and not lands) else None
        # on the plan's clock, a foot on the ground that lost its contact and found it again
        # (it bounced, or was lifted while lightly loaded) is anchored anew where it came
        # down. Not with the online pattern: measured on gravel, it halves the observer's
        # error but lands the next footsteps 1.8 cm off the plan instead of 0.6 cm (the
        # held command and the moved anchor disagree; docs/stabilizer.md §1)
        prev_contact, self._contact_odo = self._contact_odo, contact
        relocate = None
        if lands:
            relocate = 0 if side == "right" else 1
        elif not self.online:
            onset = [c and not p for c, p in zip(contact, prev_contact)]
            for i, name in enumerate(SIDES):
                if onset[i] and name != side and not onset[1 - i] and contact[1 - i]:
                    relocate = i
        aR, aL = odo.anchor_points
        anchored = (side != "right" or lands, side != "left" or lands)
        obs = self.observer.estimate(aR, aL, relocate, anchored)
        if relocate is not None:
            i = relocate
            rel = obs.R_sole[1 - i].T @ obs.R_sole[i]
            yaw = odo.anchor(SIDES[1 - i])[3] + math.atan2(rel[1, 0], rel[0, 0])
            odo.set_anchor(SIDES[i], (*obs.anchors[i].tolist(), (yaw + math.pi) % (2.0 * math.pi) - math.pi))
        code = 0
        if lands:
            pose = odo.anchor(side)
            if self.online:
                ev = live.touchdown(t, side, self.feet_now(), obs.com, obs.comd, forced=forced)
                k, timing, delay = ev["step"], ev["timing"], ev["delay_s"]
            else:
                k = self._landed
                planned_t = self.planned_touchdown(k)
                delay = t - planned_t
                timing = "early" if delay < -0.5 * self.dt else ("late" if delay > 0.5 * self.dt else "on_time")
            self._landed += 1
            self._landed_segment = live.segment
            step = self.plan.steps[k] if k < len(self.plan.steps) else None
            if step is not None:
                odo.record(Landing(side, t, k, pose, step.pose, timing, delay))
            code = 1 if side == "right" else 2
        return obs, live.sample(t), code
