"""The phase schedule of a walk: the double- and single-support segments a footstep
plan gives, with the ZMP reference's end points of each (``walking_control.wpg``'s
module docstring has the timeline). Used by the offline pattern
(``walking_control.wpg``) and, rebuilt at every touchdown, by the online one
(``walking_control.online_wpg``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sole_fem.gait import Phase, Side, other_side

if TYPE_CHECKING:
    from walking_control.footsteps import FootstepPlan

__all__ = ["Segment", "build_schedule", "stance_at"]


@dataclass
class Segment:
    """One phase of the schedule: [t0, t1] (s), the ZMP reference from ``zmp_from`` to
    ``zmp_to`` (2,) (m), the feet on the ground at its start."""

    t0: float
    t1: float
    phase: Phase
    stance: Side  # SSP: the stance side; DSP: the tie-break side (the next/last stance)
    swing: Side | None  # SSP: the swinging side
    zmp_from: np.ndarray
    zmp_to: np.ndarray
    feet: dict  # side -> (x, y, yaw) of the feet on the ground at the segment start
    swing_to: tuple | None
    heights: dict | None = None  # side -> z (m) of the feet on the ground (None: all 0)


def stance_at(seg: Segment, zmp, foot_right, foot_left) -> Side:
    """The stance foot at a sample of ``seg``: the support side in SSP; in DSP the foot
    whose centre is closer to the ZMP reference ``zmp`` (on a tie, e.g. standing at the
    start or the end, the segment's own: the next or last stance foot)."""
    if seg.phase == "ssp":
        return seg.stance
    dR = (zmp[0] - foot_right[0]) ** 2 + (zmp[1] - foot_right[1]) ** 2
    dL = (zmp[0] - foot_left[0]) ** 2 + (zmp[1] - foot_left[1]) ** 2
    return seg.stance if abs(dL - dR) <= 1e-12 else ("left" if dL < dR else "right")


def _xy(pose) -> np.ndarray:
    return np.array(pose[:2], dtype=float)


def build_schedule(plan: FootstepPlan, t: float, feet: dict, steps, lead=None, heights=None):
    """The phase segments of a walk from time ``t`` (s): feet on the ground at ``feet``
    (side -> (x, y, yaw)), ``steps`` (footsteps) still to take. Returns (segments,
    final feet).

    lead: None — the plan's start: initial hold (ZMP at the middle of the feet) and
    initial DSP (to the first stance foot); or (zmp_from (2,), landed side) — a foot has
    just touched down: the first segment is the double support that follows it, the ZMP
    from ``zmp_from`` to the landed foot's centre (to the middle of the feet, then the
    final hold, when no step is left). heights: side -> z (m) of the feet on the ground
    now (default 0); a footstep still to take lands at the height of the foot it steps
    from (terrain-blind: the ground is taken as level with the stance foot).
    """
    segs = []
    feet = dict(feet)
    z = {"right": 0.0, "left": 0.0} if heights is None else dict(heights)
    n = len(steps)
    if lead is None:
        first_stance = other_side(steps[0].side)
        mid = 0.5 * (_xy(feet["right"]) + _xy(feet["left"]))
        if plan.initial_hold > 0:
            segs.append(
                Segment(t, t + plan.initial_hold, "dsp", first_stance, None, mid, mid, dict(feet), None, dict(z))
            )
            t += plan.initial_hold
        segs.append(
            Segment(
                t,
                t + plan.initial_dsp,
                "dsp",
                first_stance,
                None,
                mid,
                _xy(feet[first_stance]),
                dict(feet),
                None,
                dict(z),
            )
        )
        t += plan.initial_dsp
    else:
        zmp_from, landed = lead
        t = _transfer(segs, plan, t, feet, z, np.asarray(zmp_from, dtype=float), landed, last=n == 0)
    for k, step in enumerate(steps):
        stance = other_side(step.side)
        c = _xy(feet[stance])
        segs.append(Segment(t, t + plan.ssp, "ssp", stance, step.side, c, c, dict(feet), step.pose, dict(z)))
        t += plan.ssp
        feet[step.side] = step.pose
        z[step.side] = z[stance]
        t = _transfer(segs, plan, t, feet, z, c, step.side, last=k == n - 1)
    return segs, feet


def _transfer(
    segs: list, plan: FootstepPlan, t: float, feet: dict, z: dict, zmp_from, landed: Side, last: bool
) -> float:
    """Append the double support after ``landed`` touched down (the final one and the
    final hold when ``last``); return the time after it."""
    if not last:
        segs.append(
            Segment(t, t + plan.dsp, "dsp", landed, None, zmp_from, _xy(feet[landed]), dict(feet), None, dict(z))
        )
        return t + plan.dsp
    end = 0.5 * (_xy(feet["right"]) + _xy(feet["left"]))
    stance = other_side(landed)
    segs.append(Segment(t, t + plan.final_dsp, "dsp", stance, None, zmp_from, end, dict(feet), None, dict(z)))
    t += plan.final_dsp
    if plan.final_hold > 0:
        segs.append(Segment(t, t + plan.final_hold, "dsp", stance, None, end, end, dict(feet), None, dict(z)))
        t += plan.final_hold
    return t
