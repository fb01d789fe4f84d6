"""Walking pattern generator: footstep plan → ZMP reference → COM by preview control,
plus swing-foot trajectories (paper §VI-A, ``docs/controller.md`` §5; Kajita et al., ICRA 2003).

World frame W: x forward, y left, z up, ground at z = 0. A foot pose is that of its
sole frame (centre of the sole, the ``r_sole`` / ``l_sole`` frame), given as
(x, y, yaw) on the ground (m, m, rad) or (x, y, z, yaw) in the air; feet stay
horizontal (roll = pitch = 0).

Timeline of a plan with footsteps 1..n (each footstep moves one foot, sides
alternate; the first stance foot is the one that does not move first):

    initial hold ZMP at the middle of the initial feet (lets the preview controller
                 start the COM early: with 1 s the ZMP of the COM stays within 2 mm of
                 its reference from the very start, without it 18 cm at t = 0)
    initial DSP  ZMP: middle of the initial feet → first stance-foot centre
    SSP k        ZMP at the stance-foot centre; the other foot swings to footstep k
    DSP k        ZMP: stance-foot centre → centre of footstep k   (k < n)
    final DSP    ZMP: last stance-foot centre → middle of the final feet
    final hold   ZMP at the middle of the final feet, the COM comes to rest
    (after the end everything holds)

ZMP transfers and the swing motion: ``walking_control.swing``; the phase segments:
``walking_control.schedule``.

COM (both axes independently): the cart-table model with jerk input, sampled at dt,
tracked by Kajita's preview controller (``walking_control.preview``). Between samples
the COM is the exact cubic of the held jerk, so ``sample(t)`` at any t returns the
model's own trajectory.

Reach limits checked for every footstep: ``walking_control.reach``.

Modules (this one re-exports their public names)
-------------------------------------------------
- ``walking_control.footsteps``: ``Footstep(side, x, y, yaw=0.0)``, ``FootstepPlan``
  (``from_steps(...)``, ``paper()``, ``from_dict`` / ``to_dict``, ``load`` / ``save``,
  ``duration``, ``final_feet()``, ``final_com()``);
- ``walking_control.reach``: the leg-reach limits;
- ``walking_control.preview``: ``WpgConfig(dt, preview_time, q_e, r, gravity, ...)``,
  ``cart_table``, ``preview_gains(dt, com_height, gravity, preview_steps, q_e, r)``;
- ``walking_control.swing``: ``swing_trajectory`` and the quintic / bump profiles;
- ``walking_control.schedule``: ``build_schedule``;
- ``walking_control.pattern_plot``: the pattern's figure;
- this module: ``WalkingPattern.generate(plan, config=None)`` (or ``generate_pattern``):
  arrays ``t, com, comd, comdd, zmp_ref, zmp_model, foot_right, foot_left`` (over the
  grid), ``sample(t) -> PatternSample``, ``duration``, ``final_com``, ``plot(path)``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sole_fem.checks import number
from sole_fem.gait import SIDES, Phase, Side
from walking_control.footsteps import HIP_SPACING, MAX_STEP_HEIGHT, Footstep, FootstepPlan
from walking_control.preview import WpgConfig, cart_table, preview_gains
from walking_control.reach import MAX_RELATIVE_YAW, MAX_STEP, MAX_WIDTH, MIN_WIDTH
from walking_control.schedule import Segment, build_schedule, stance_at
from walking_control.swing import quintic, swing_trajectory

_XY_YAW = np.array([0, 1, 3])  # (x, y, yaw) of a pose (x, y, z, yaw)

__all__ = [
    "SIDES",
    "MAX_STEP",
    "MIN_WIDTH",
    "MAX_WIDTH",
    "MAX_RELATIVE_YAW",
    "MAX_STEP_HEIGHT",
    "HIP_SPACING",
    "Footstep",
    "FootstepPlan",
    "WpgConfig",
    "cart_table",
    "preview_gains",
    "swing_trajectory",
    "build_schedule",
    "PatternSample",
    "WalkingPattern",
    "generate_pattern",
]


@dataclass
class PatternSample:
    """The references at one instant (world frame).

    t (s); phase "dsp"/"ssp"; stance: the SSP support side, in DSP the foot closer to
    the ZMP reference (on a tie, e.g. standing at the start or the end: the stance foot
    of the next SSP, or of the last one at the end); contact_right / contact_left: support flags;
    foot_right / foot_left: sole poses (x, y, z, yaw) (m, rad), foot_*_vel their rates
    (m/s, rad/s); com, comd, comdd: COM position/velocity/acceleration (2,) (m, m/s,
    m/s²) at height com_height (m); zmp: the ZMP reference (2,) (m).
    """

    t: float
    phase: Phase
    stance: Side
    contact_right: bool
    contact_left: bool
    foot_right: np.ndarray
    foot_left: np.ndarray
    foot_right_vel: np.ndarray
    foot_left_vel: np.ndarray
    com: np.ndarray
    comd: np.ndarray
    comdd: np.ndarray
    zmp: np.ndarray
    com_height: float

    def pose(self, side: Side) -> np.ndarray:
        """(x, y, yaw) of a foot's sole centre, for the distribution layer."""
        f = self.foot_right if side == "right" else self.foot_left
        return np.asarray(f, dtype=float)[_XY_YAW]


class WalkingPattern:
    """A generated walking pattern (build with ``WalkingPattern.generate(plan)``).

    Grid arrays (n = number of samples, spacing ``dt``): ``t`` (n,), ``com``, ``comd``,
    ``comdd``, ``zmp_ref``, ``zmp_model`` (n, 2) (``zmp_model`` = c − c̈ z_c/g of the
    generated COM), ``foot_right`` / ``foot_left`` (n, 4), ``phase`` (n,) str,
    ``contact`` (n, 2) bool; ``zmp_tracking_error`` (2,) max |zmp_model − zmp_ref| (m)
    (paper plan: 0.11 mm on x, 1.6 mm on y).
    """

    def __init__(self, plan: FootstepPlan, config: WpgConfig | None = None):
        self.plan = plan
        self.config = config or WpgConfig()
        cfg = self.config  # checked by WpgConfig itself
        self.dt = float(cfg.dt)
        self.gravity = float(cfg.gravity)
        self.com_height = plan.com_height
        self.duration = plan.duration
        self._build_segments()
        self._starts = [s.t0 for s in self._segments]
        self._run_preview()
        self._fill_arrays()

    @classmethod
    def generate(cls, plan: FootstepPlan, config: WpgConfig | None = None) -> WalkingPattern:
        return cls(plan, config)

    # -------------------------------------------------------------- schedule
    def _build_segments(self) -> None:
        p = self.plan
        feet = {"right": tuple(p.initial_right), "left": tuple(p.initial_left)}
        self._segments, self._final_feet = build_schedule(p, 0.0, feet, p.steps)

    def _segment(self, t: float) -> Segment:
        i = bisect.bisect_right(self._starts, t) - 1
        return self._segments[min(max(i, 0), len(self._segments) - 1)]

    def zmp_reference(self, t: float, seg: Segment | None = None) -> np.ndarray:
        """The ZMP reference (2,) at time t (s)."""
        seg = seg or self._segment(t)
        s = quintic((t - seg.t0) / (seg.t1 - seg.t0))[0]
        return seg.zmp_from + s * (seg.zmp_to - seg.zmp_from)

    def feet(self, t: float, seg: Segment | None = None):
        """(pose_R, pose_L, vel_R, vel_L, contact_R, contact_L, segment) at time t (s);
        poses (x, y, z, yaw)."""
        seg = seg or self._segment(t)
        out = {}
        for side in SIDES:
            if seg.phase == "ssp" and side == seg.swing and t <= seg.t1:
                pos, vel, _ = swing_trajectory(
                    seg.feet[side], seg.swing_to, self.plan.step_height, seg.t1 - seg.t0, max(t - seg.t0, 0.0)
                )
                out[side] = (pos, vel, False)
            else:
                f = seg.feet[side] if not (seg.phase == "ssp" and side == seg.swing) else seg.swing_to
                assert f is not None  # an SSP segment has its swing target
                out[side] = (np.array((f[0], f[1], 0.0, f[2])), np.zeros(4), True)
        return out["right"][0], out["left"][0], out["right"][1], out["left"][1], out["right"][2], out["left"][2], seg

    # -------------------------------------------------------------- preview
    def _run_preview(self) -> None:
        cfg = self.config
        dt = self.dt
        n = int(math.floor(self.duration / dt + 1e-9)) + 1
        npv = max(1, int(round(cfg.preview_time / dt)))
        self._G = preview_gains(dt, self.com_height, self.gravity, npv, cfg.q_e, cfg.r)
        G_i, G_x, G_p = self._G
        A, B, C = cart_table(dt, self.com_height, self.gravity)
        t_all = np.arange(n + npv + 1) * dt
        ref = np.array([self.zmp_reference(min(t, self.duration)) for t in t_all])  # hold after the end
        # preview term of every tick at once: Σ_j G_p[j] ref[k+1+j]
        windows = np.lib.stride_tricks.sliding_window_view(ref[1:], npv, axis=0)  # (n+1, 2, npv)
        preview = windows[:n] @ G_p  # (n, 2)
        x = np.zeros((3, 2))
        x[0] = ref[0]  # COM at rest above the initial ZMP
        err_sum = np.zeros(2)
        states = np.empty((n, 3, 2))
        jerks = np.empty((n, 2))
        for k in range(n):
            states[k] = x
            err_sum += C @ x - ref[k]
            u = -G_i * err_sum - G_x @ x - preview[k]
            jerks[k] = u
            x = A @ x + np.outer(B, u)
        self._poly = np.concatenate([states, jerks[:, None, :]], axis=1)  # (n, 4, 2): c, ċ, c̈, jerk
        self.t = np.arange(n) * dt
        self.com, self.comd, self.comdd = states[:, 0], states[:, 1], states[:, 2]
        self.jerk = jerks
        self.zmp_ref = ref[:n]
        self.zmp_model = states[:, 0] - self.com_height / self.gravity * states[:, 2]
        #: max |ZMP of the COM − ZMP reference| over the pattern, per axis (m)
        self.zmp_tracking_error = np.abs(self.zmp_model - self.zmp_ref).max(axis=0)
        self._final_state = x  # one sample past the last

    def _fill_arrays(self) -> None:
        n = len(self.t)
        self.foot_right = np.empty((n, 4))
        self.foot_left = np.empty((n, 4))
        self.contact = np.empty((n, 2), dtype=bool)
        self.phase = np.empty(n, dtype=object)
        for k, t in enumerate(self.t):
            pR, pL, _, _, cR, cL, seg = self.feet(t)
            self.foot_right[k], self.foot_left[k] = pR, pL
            self.contact[k] = (cR, cL)
            self.phase[k] = seg.phase

    # -------------------------------------------------------------- queries
    @property
    def final_com(self) -> np.ndarray:
        """COM (x, y) at the end of the pattern (m)."""
        return self.com[-1].copy()

    def sample(self, t: float) -> PatternSample:
        """All references at time t (s); before 0 and after ``duration`` they hold."""
        t = min(max(number("t", t), 0.0), self.duration)
        k = min(int(t / self.dt + 1e-9), len(self.t) - 1)
        s = t - k * self.dt
        # exact cubic of the held jerk between samples
        M = np.array([[1.0, s, 0.5 * s * s, s**3 / 6.0], [0.0, 1.0, s, 0.5 * s * s], [0.0, 0.0, 1.0, s]])
        com, comd, comdd = M @ self._poly[k]
        pR, pL, vR, vL, cR, cL, seg = self.feet(t)
        zmp = self.zmp_reference(t, seg)
        stance = stance_at(seg, zmp, pR, pL)
        return PatternSample(t, seg.phase, stance, cR, cL, pR, pL, vR, vL, com, comd, comdd, zmp, self.com_height)

    def plot(self, path) -> Path:
        """PNG of the pattern (``walking_control.pattern_plot``), written atomically."""
        from walking_control.pattern_plot import plot_pattern

        return plot_pattern(self, path)


def generate_pattern(plan: FootstepPlan, config: WpgConfig | None = None) -> WalkingPattern:
    """Shorthand for ``WalkingPattern.generate(plan, config)``."""
    return WalkingPattern(plan, config)
