"""walking_control.pattern_plot: the pattern's figure is a PNG, written atomically."""

import os

from walking_control.footsteps import FootstepPlan
from walking_control.pattern_plot import plot_pattern
from walking_control.wpg import WalkingPattern


def test_plot_writes_a_png(tmp_path):
    wp = WalkingPattern(FootstepPlan.from_steps(2, 0.05, initial_dsp=1.0, final_dsp=1.0))
    out = wp.plot(tmp_path / "pattern.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = plot_pattern(wp, tmp_path / "again.png")
    assert again.stat().st_size > 10_000 and sorted(os.listdir(tmp_path)) == ["again.png", "pattern.png"]
