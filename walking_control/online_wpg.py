"""Online walking pattern: the preview controller replanned at every touchdown
(docs/stabilizer.md §2; the paper's future work, §VII).

``OnlinePattern(plan, config)`` gives the same ``PatternSample`` stream as the offline
``walking_control.wpg.WalkingPattern`` (the same schedule and the same preview law, run
one tick at a time; equal to rounding as long as nothing happens) and changes the plan
only when the robot reports what the plan did not foresee:

- **Touchdown** (``touchdown(t, side, feet, com, comd)``, from the leg odometry): the
  schedule is rebuilt from now by ``walking_control.wpg.build_schedule``: the double
  support that follows the landing starts *now* (an early landing shortens the swing, a
  late one lengthens it: the phase timing shifts instead of being fought), the feet on
  the ground are where the odometry says (x, y, z, yaw), the footsteps still to take
  keep their planned *world* poses (so the next swing corrects a landing error, within
  the plan's reach limits), and the ZMP reference starts from the actual stance foot.
  The preview controller's state is reset to the estimated COM position and velocity
  (``replan_from_estimate``; its acceleration — the model's ZMP — is kept continuous)
  and its integral of the ZMP error carries over; the COM reference is then recomputed,
  tick by tick, by the same preview law (``wpg.preview_gains``).
- **No ground at the end of a swing** (``online``: a swing ends only at its touchdown):
  the pattern time stops — the ZMP reference stays on the stance foot and the preview
  keeps running on it — and the swing foot keeps going down at ``search_speed`` to at
  most ``search_depth`` below its planned height. ``wait_expired(t)`` turns true after
  ``max_wait`` s; the controller then takes the foot as landed where it is.
- **Safe stop** (``stop(t, feet)``, from the fallback logic): no further footstep. In
  single support the swing finishes and its landing's double support becomes the final
  one; in double support the ZMP goes to the middle of the feet from now; then the
  pattern holds.

With ``online = False`` (the paper's offline WPG) the segments follow the plan's clock and
only ``stop`` changes them. Cost per tick: one dot product of the preview gains with the
next ``preview_time`` of ZMP reference (320 samples at 5 ms); a replan evaluates the ZMP
reference of the rest of the walk once, vectorized (``softsole bench`` reports both).

Public API: ``OnlinePattern``: ``sample(t)``, ``swing()``, ``planned_touchdown()``,
``touchdown(...)``, ``stop(...)``, ``wait_expired(t)``, ``duration``, ``final_com``,
``final_feet``, ``next_step``, ``replans``, ``waiting``, ``stopped``, ``events``, and
``offline`` (the ``WalkingPattern`` of the initial plan, for reach checks and plots).
"""

from __future__ import annotations

import math

import numpy as np

from sole_fem.gait import SIDES, Side, check_side, other_side
from walking_control.footsteps import FootstepPlan
from walking_control.online_wpg_kernels import preview_advance, preview_jerk, sample_between, swing_foot
from walking_control.preview import WpgConfig, cart_table
from walking_control.reach import wrap_angle
from walking_control.schedule import build_schedule, stance_at
from walking_control.wpg import PatternSample, WalkingPattern

__all__ = ["OnlinePattern"]

_EPS = 1e-9
_CHUNK = 400  # samples of ZMP reference computed at a time beyond the preview horizon
_AT_REST = np.zeros(4)  # the rate of a foot on the ground (read-only: shared by the samples)
_AT_REST.flags.writeable = False
_FLAT = {"right": 0.0, "left": 0.0}  # the feet's heights of a segment on flat ground (read only)


def _zmp_samples(segs: list, times: np.ndarray) -> np.ndarray:
    """ZMP reference (n, 2) of ``segs`` at ``times`` (held after the last segment),
    the quintic transfer of ``WalkingPattern.zmp_reference`` vectorized."""
    starts = np.array([s.t0 for s in segs])
    ends = np.array([s.t1 for s in segs])
    idx = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(segs) - 1)
    tau = np.clip((times - starts[idx]) / (ends[idx] - starts[idx]), 0.0, 1.0)
    s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    z0 = np.array([seg.zmp_from for seg in segs])[idx]
    z1 = np.array([seg.zmp_to for seg in segs])[idx]
    return z0 + s[:, None] * (z1 - z0)


class OnlinePattern:
    """The walking pattern, replanned at touchdowns (see module docstring).

    plan: ``FootstepPlan``; config: ``WpgConfig`` (``online``, ``replan_from_estimate``,
    ``search_speed``, ``search_depth`` and ``max_wait`` drive the online behaviour).
    """

    def __init__(self, plan: FootstepPlan, config: WpgConfig | None = None):
        self.config = config or WpgConfig()
        self.offline = WalkingPattern(plan, self.config)
        self.plan = plan
        self.dt = self.offline.dt
        self.com_height = plan.com_height
        self._online = bool(self.config.online)
        self._G_i, self._G_x, self._G_p = self.offline._G
        self._npv = len(self._G_p)
        self._A, self._B, self._C = cart_table(self.dt, self.com_height, self.offline.gravity)
        # the preview law's matrices in one array for the tick kernel: rows A (3), B, C, G_x
        self._law = np.vstack([self._A, self._B, self._C, self._G_x])
        # live state, from the offline pattern's start
        off = self.offline
        self._segs = list(off._segments)
        self._seg_i = 0
        self._final_feet = dict(off._final_feet)
        n_ref = len(off.t) + self._npv + 2
        self._ref = np.vstack([off.zmp_ref, np.repeat(off.zmp_ref[-1:], n_ref - len(off.t), axis=0)])
        self._ref_end = n_ref
        self._t0 = 0.0  # real time of ref[0] (and of the schedule's start)
        self._i = 0  # ref index of the current tick
        self._t_tick = 0.0  # real time of the current tick
        # the preview state in one array (views): x = [c, ċ, c̈] (3, 2), the jerk u, the Σ of
        # the ZMP error up to the previous tick and up to this one; always written in place
        self._state = np.zeros((6, 2))
        self._x, self._u, self._err_before, self._err = (self._state[0:3], *self._state[3:6])
        self._x[:] = off._poly[0, :3]
        self._control()
        self._next_step = 0
        self._stop_requested = False
        self._stopped = False
        self._wait_from: float | None = None
        self.replans = 0
        self.events: list[dict] = []
        self._shared_seg = None  # the segment of ``_shared`` (``_segment_shared``)
        self._shared: tuple = ()

    # ------------------------------------------------------------------ queries
    @property
    def duration(self) -> float:
        """Planned end of the walk in real time (s): moves with early / late landings."""
        delay = 0.0 if self._wait_from is None else self._t_tick - self._wait_from + self.dt
        return self._segs[-1].t1 + delay

    @property
    def final_feet(self) -> tuple:
        """(pose_R, pose_L) of the final feet as now planned, each (x, y, yaw)."""
        return self._final_feet["right"], self._final_feet["left"]

    @property
    def final_com(self) -> np.ndarray:
        """(x, y) where the COM comes to rest as now planned: the middle of the final feet (m)."""
        r, l = self.final_feet
        return np.array([(r[0] + l[0]) / 2.0, (r[1] + l[1]) / 2.0])

    @property
    def next_step(self) -> int:
        """Index in ``plan.steps`` of the next footstep to land (len(steps) once all have)."""
        return self._next_step

    @property
    def waiting(self) -> bool:
        """True while a swing foot is past its planned end and looking for the ground."""
        return self._wait_from is not None

    @property
    def stopped(self) -> bool:
        """True once a safe stop has removed the remaining footsteps."""
        return self._stopped

    def _tau(self) -> float:
        """Pattern time of the current tick (s)."""
        return self._t0 + self._i * self.dt

    @property
    def segment(self):
        return self._segs[self._seg_i]

    def swing(self, t: float | None = None):
        """(side, progress) of the swing at tick time t (default: the current tick):
        time since lift-off over the SSP time (> 1 while waiting for the ground);
        (None, None) in double support."""
        if t is not None:
            self._advance_to(float(t))
        seg = self._segs[self._seg_i]
        if seg.phase != "ssp":
            return None, None
        extra = 0.0 if self._wait_from is None else self._t_tick - self._wait_from + self.dt
        return seg.swing, (self._tau() + extra - seg.t0) / (seg.t1 - seg.t0)

    def planned_touchdown(self) -> float | None:
        """Planned end of the current swing (real time, s); None in double support."""
        seg = self.segment
        return seg.t1 if seg.phase == "ssp" else None

    def wait_expired(self, t: float) -> bool:
        """True once a wait for the ground has lasted ``max_wait`` (s)."""
        return self._wait_from is not None and t - self._wait_from >= self.config.max_wait - _EPS

    # ------------------------------------------------------------------ preview
    def _ref_row(self) -> int:
        """The reference row of the current tick (the samples extended as needed)."""
        i, n0 = self._i, len(self._ref)
        if i + self._npv + 2 > n0 and n0 < self._ref_end:
            n1 = min(n0 + _CHUNK, self._ref_end)
            self._ref = np.vstack([self._ref, _zmp_samples(self._segs, self._t0 + np.arange(n0, n1) * self.dt)])
            n0 = n1
        return i if i < n0 else n0 - 1

    def _control(self) -> None:
        """Jerk of the current tick: the preview law of ``WalkingPattern``, one tick."""
        i = self._ref_row()
        self._err[:], self._u[:] = preview_jerk(
            self._x, self._err_before, self._C, self._ref, i, self._G_i, self._G_x, self._G_p
        )

    def _next_tick(self) -> None:
        """Advance the state by one tick of real time (cart step and jerk: one kernel,
        ``preview_advance`` on the state array, which also moves the error sum into
        ``_err_before``)."""
        self._t_tick += self.dt
        seg = self._segs[self._seg_i]
        tau_next = self._t0 + (self._i + 1) * self.dt
        if self._online and seg.phase == "ssp" and tau_next > seg.t1 + _EPS:
            if self._wait_from is None:  # the swing is over and has not landed
                self._wait_from = self._t_tick
                self.events.append(
                    {"t": self._t_tick, "event": "wait_for_ground", "side": seg.swing, "step": self._next_step}
                )
        else:
            self._i += 1
            # move on to the segment of the tick's pattern time
            while self._seg_i + 1 < len(self._segs) and tau_next >= self._segs[self._seg_i].t1 - _EPS:
                seg = self._segs[self._seg_i]
                if seg.phase == "ssp":
                    if self._online:
                        break  # a swing ends at its touchdown only
                    self._next_step += 1  # the paper's clock: the foot is down at the planned time
                    if self._stop_requested and not self._stopped:
                        self._seg_i += 1
                        self._stop_at(tau_next, None)
                        break
                self._seg_i += 1
        i = self._ref_row()
        preview_advance(self._law, self._state, self._ref, i, self._G_i, self._G_p)

    def _advance_to(self, t: float) -> None:
        while self._t_tick + self.dt <= t + _EPS:
            self._next_tick()

    def _rebuild(self, t: float, feet: dict, steps, lead) -> None:
        """A new schedule and ZMP reference from real time t (a tick); the preview
        state is kept (the caller resets what it must)."""
        poses = {s: (float(feet[s][0]), float(feet[s][1]), float(feet[s][3])) for s in SIDES}
        heights = {s: float(feet[s][2]) for s in SIDES}
        segs, final = build_schedule(self.plan, t, poses, steps, lead=lead, heights=heights)
        self._segs = segs
        self._seg_i = 0
        self._final_feet = final
        # the ZMP reference is sampled ahead of the current tick in chunks (``_control``
        # extends it): a replan costs one preview horizon, not the rest of the walk
        self._ref_end = int(math.ceil((segs[-1].t1 - t) / self.dt)) + self._npv + 2
        self._ref = _zmp_samples(segs, t + np.arange(min(self._npv + _CHUNK, self._ref_end)) * self.dt)
        self._t0 = t
        self._i = 0
        self._t_tick = t
        self._wait_from = None
        self.replans += 1

    # ------------------------------------------------------------------ events
    def touchdown(self, t: float, side: Side, feet: dict, com=None, comd=None, forced: bool = False) -> dict:
        """A foot has landed at tick time t: rebuild the rest of the walk from now.

        feet: side -> (x, y, z, yaw) of both feet on the ground now (the odometry's
        anchors; m, rad); com, comd: the estimated COM position / velocity (≥ 2,) (m, m/s)
        the preview restarts from (None, or ``replan_from_estimate`` False: keep the
        pattern's own). Returns the event (planned step, timing, delay).
        """
        check_side("side", side)
        self._advance_to(t)
        seg = self.segment
        if seg.phase != "ssp" or seg.swing != side:
            raise ValueError(f"touchdown of the {side} foot at t = {t:.3f} s, but the pattern has no {side} swing now")
        k = self._next_step
        delay = t - seg.t1 if self._wait_from is None else t - self._wait_from + self.dt
        timing = "early" if delay < -0.5 * self.dt else "late" if delay > 0.5 * self.dt else "on_time"
        event = {
            "t": t,
            "event": "touchdown_forced" if forced else "touchdown",
            "side": side,
            "step": k,
            "timing": timing,
            "delay_s": delay,
            "planned_t": seg.t1,
        }
        self.events.append(event)
        self._next_step = k + 1
        rest = [] if self._stop_requested else list(self.plan.steps[k + 1 :])
        if self._stop_requested and not self._stopped:
            self._stopped = True
            self.events.append({"t": t, "event": "safe_stop"})
        lead = (np.array([feet[other_side(side)][0], feet[other_side(side)][1]], dtype=float), side)
        x_keep = self._x.copy()
        self._rebuild(t, feet, rest, lead)
        self._x[:] = x_keep
        if com is not None and comd is not None and self.config.replan_from_estimate:
            self._x[0] = np.asarray(com, dtype=float)[:2]
            self._x[1] = np.asarray(comd, dtype=float)[:2]
        # the integral of the ZMP error carries over (``_err_before``): restarting it makes
        # the preview's jerk jump by G_i times what it held
        self._control()
        return event

    def stop(self, t: float, feet: dict) -> None:
        """Safe stop at tick time t: no footstep after the current one (module
        docstring). feet: side -> (x, y, z, yaw) of the feet now (m, rad)."""
        if self._stop_requested:
            return
        self._stop_requested = True
        self.events.append({"t": t, "event": "safe_stop_requested"})
        self._advance_to(t)
        if self.segment.phase == "ssp":
            return  # the swing lands first; its double support becomes the final one
        self._stop_at(t, feet)
        self._control()

    def _stop_at(self, t: float, feet) -> None:
        seg = self.segment
        if feet is None:
            feet = {s: (*seg.feet[s][:2], (seg.heights or {}).get(s, 0.0), seg.feet[s][2]) for s in SIDES}
        zmp_now = self._ref[min(self._i, len(self._ref) - 1)].copy()
        x_keep = self._x.copy()
        self._rebuild(t, feet, [], (zmp_now, other_side(seg.stance)))
        self._stopped = True
        self._x[:] = x_keep
        self._err_before[:] = 0.0  # the caller computes this tick's jerk
        self.events.append({"t": t, "event": "safe_stop"})

    # ------------------------------------------------------------------ sampling
    def sample(self, t: float) -> PatternSample:
        """All references at real time t (s); t must not go backwards by more than a tick."""
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be finite (s), got {t!r}")
        self._advance_to(t)
        seg = self._segs[self._seg_i]
        s = max(t - self._t_tick, 0.0)
        tau = self._tau() + (0.0 if self._wait_from is not None else s)
        if seg is not self._shared_seg:
            self._shared_seg, self._shared = seg, self._segment_shared(seg)
        ends, feet, xy = self._shared
        ssp = seg.phase == "ssp"
        tau_seg = min(tau, seg.t1) if ssp else tau
        # the COM's cubic of the held jerk and the ZMP reference: one kernel, one array
        out = np.empty(8)
        z = sample_between(self._x, self._u, s, (tau_seg - seg.t0) / (seg.t1 - seg.t0), ends, out)
        com, comd, comdd, zmp = out[0:2], out[2:4], out[4:6], out[6:8]
        if ssp:
            pR, pL, vR, vL, cR, cL = self._swing_feet(seg, feet, tau_seg, t)
            xyR, xyL = pR, pL
        else:
            (pR, pL, vR, vL, cR, cL), (xyR, xyL) = feet, xy
        stance = stance_at(seg, z, xyR, xyL)
        return PatternSample(t, seg.phase, stance, cR, cL, pR, pL, vR, vL, com, comd, comdd, zmp, self.com_height)

    def _segment_shared(self, seg) -> tuple:
        """What every sample of ``seg`` shares, made once per segment: its ZMP ends
        [x0, y0, x1, y1] (an array); in double support the feet (pose_R, pose_L, vel_R, vel_L,
        contact_R, contact_L) and their poses as lists (for ``stance_at``), in single
        support the stance foot's pose and the swing's constants (``_swing_feet``); poses
        (x, y, z, yaw), read-only arrays (every sample of the segment returns them)."""
        h = seg.heights or _FLAT
        ends = np.array((*seg.zmp_from.tolist(), *seg.zmp_to.tolist()))
        if seg.phase == "ssp":
            side = seg.swing
            f0, f1 = seg.feet[side], seg.swing_to
            z0 = h[side]  # the swing ends level with the stance foot
            d = (f1[0] - f0[0], f1[1] - f0[1], h[seg.stance] - z0, wrap_angle(f1[2] - f0[2]))
            # the swing kernel's constants: start pose, distance, step height, duration
            consts = np.array((f0[0], f0[1], z0, f0[2], *d, self.plan.step_height, seg.t1 - seg.t0))
            swing = (side, consts, seg.t1 - seg.t0)
            return ends, (self._ground_pose(seg, other_side(side), h), swing), None
        pR, pL = self._ground_pose(seg, "right", h), self._ground_pose(seg, "left", h)
        return ends, (pR, pL, _AT_REST, _AT_REST, True, True), (pR.tolist(), pL.tolist())

    def _swing_feet(self, seg, shared: tuple, tau: float, t: float):
        """(pose_R, pose_L, vel_R, vel_L, contact_R, contact_L) in single support at pattern
        time tau (real time t); shared: the stance foot's pose and the swing (side, the
        constants of ``online_wpg_kernels.swing_foot``: start pose (x, y, z, yaw), its
        distance to the target per coordinate (the yaw's the shortest angle), step height,
        duration T; T), ``_segment_shared``. The swing foot's pose and rate are views of
        one array; poses (x, y, z, yaw)."""
        ground, (side, consts, T) = shared
        out = np.empty(8)
        swing_foot((tau - seg.t0) / T, consts, out)
        pos, vel = out[0:4], out[4:8]
        if self._wait_from is not None:  # look for the ground below the plan
            cfg = self.config
            dz = min(cfg.search_speed * (t - self._wait_from + self.dt), cfg.search_depth)
            pos[2] -= dz
            vel[:] = 0.0
            vel[2] = -cfg.search_speed if dz < cfg.search_depth else 0.0
        if side == "right":
            return pos, ground, vel, _AT_REST, False, True
        return ground, pos, _AT_REST, vel, True, False

    @staticmethod
    def _ground_pose(seg, side: Side, h: dict) -> np.ndarray:
        """The pose (x, y, z, yaw) of a foot on the ground over ``seg``, read-only."""
        f = seg.feet[side]
        pose = np.array((f[0], f[1], h[side], f[2]))
        pose.flags.writeable = False
        return pose
