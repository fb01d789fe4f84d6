"""The figure of a walking pattern (``WalkingPattern.plot``): ZMP reference, model ZMP
and COM on x and y over time, and the footprints seen from above."""

from __future__ import annotations

from pathlib import Path

from sole_fem.atomic import save_figure

__all__ = ["plot_pattern"]


def plot_pattern(pattern, path) -> Path:
    """PNG of the pattern: ZMP reference, model ZMP and COM on x and y over time,
    and the footprints seen from above. Written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from walking_control.support_area import foot_polygon

    path = Path(path)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for i, name in enumerate("xy"):
        ax = axes[i]
        ax.plot(pattern.t, pattern.zmp_ref[:, i], label="ZMP reference")
        ax.plot(pattern.t, pattern.zmp_model[:, i], "--", label="ZMP of the COM (c − c̈/ω²)")
        ax.plot(pattern.t, pattern.com[:, i], label="COM")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{name} [m]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    ax = axes[2]
    feet = [("right", pattern.plan.initial_right), ("left", pattern.plan.initial_left)] + [
        (s.side, s.pose) for s in pattern.plan.steps
    ]
    for side, pose in feet:
        poly = foot_polygon(pose[:2], pose[2], 0.224, 0.13)
        ax.fill(poly[:, 0], poly[:, 1], alpha=0.25, color="tab:red" if side == "right" else "tab:blue")
    ax.plot(pattern.zmp_ref[:, 0], pattern.zmp_ref[:, 1], label="ZMP reference")
    ax.plot(pattern.com[:, 0], pattern.com[:, 1], label="COM")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.suptitle(f"Walking pattern: {len(pattern.plan.steps)} footsteps, {pattern.duration:.1f} s")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return path
