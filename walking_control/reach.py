"""Leg-reach limits of a footstep (``walking_control.footsteps.FootstepPlan`` checks
every footstep with them).

The swing foot is checked against the stance foot, in the stance-foot frame: it
travels at most ``MAX_STEP`` = 0.35 m, lands at most 0.35 m ahead of/behind the
stance foot, at a lateral distance in [``MIN_WIDTH``, ``MAX_WIDTH``] = [0.10, 0.35] m
on its own side, and within ``MAX_RELATIVE_YAW`` = 0.6 rad of the stance foot's yaw.
"""

from __future__ import annotations

import math

__all__ = ["MAX_STEP", "MIN_WIDTH", "MAX_WIDTH", "MAX_RELATIVE_YAW", "wrap_angle", "check_reach"]

MAX_STEP = 0.35  # m
MIN_WIDTH = 0.10  # m
MAX_WIDTH = 0.35  # m
MAX_RELATIVE_YAW = 0.6  # rad


def wrap_angle(a: float) -> float:
    """``a`` (rad) wrapped to [-π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def check_reach(label: str, side: str, new, old, stance) -> None:
    """Leg-reach limits for a foot of ``side`` landing at ``new`` from ``old`` while the
    other foot stands at ``stance`` (poses (x, y, yaw))."""
    travel = math.hypot(new[0] - old[0], new[1] - old[1])
    if travel > MAX_STEP + 1e-12:
        raise ValueError(f"{label} moves the {side} foot {travel:.3f} m: beyond the leg reach of {MAX_STEP} m")
    c, s = math.cos(stance[2]), math.sin(stance[2])
    dx, dy = new[0] - stance[0], new[1] - stance[1]
    fwd, lat = c * dx + s * dy, -s * dx + c * dy
    if abs(fwd) > MAX_STEP + 1e-12:
        raise ValueError(
            f"{label} puts the {side} foot {fwd:+.3f} m ahead of the stance foot: beyond the leg reach of ±{MAX_STEP} m"
        )
    width = lat if side == "left" else -lat
    if not (MIN_WIDTH - 1e-12 <= width <= MAX_WIDTH + 1e-12):
        raise ValueError(
            f"{label}: the {side} foot is {width:.3f} m to its side of the stance foot; the foot-to-foot width "
            f"must be in [{MIN_WIDTH}, {MAX_WIDTH}] m"
        )
    dyaw = abs(wrap_angle(new[2] - stance[2]))
    if dyaw > MAX_RELATIVE_YAW + 1e-12:
        raise ValueError(
            f"{label}: the feet would be {dyaw:.3f} rad apart in yaw; at most {MAX_RELATIVE_YAW} rad is allowed"
        )
