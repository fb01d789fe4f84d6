"""Figures: every PNG is written, readable, and nothing half-written is left."""

from __future__ import annotations

import os

import numpy as np
import pytest

from cosim import plots
from cosim.logs import read_npz, write_npz

MG = 39.0 * 9.81


def _log(n=40):
    import pinocchio as pin

    from walking_control.robot_model import build_pinocchio_model, half_sitting_q

    model = build_pinocchio_model()
    q0 = half_sitting_q(model)
    base = pin.XYZQUATToSE3(q0[:7])
    t = np.arange(n) * 0.005
    s = np.sin(2 * np.pi * t)
    log = {
        "ctrl.t": t,
        "ctrl.com_ref": np.c_[0.01 * s, 0.02 * s],
        "ctrl.com_meas": np.c_[0.011 * s, 0.021 * s],
        "ctrl.zmp_ref": np.c_[0.02 * s, 0.05 * s],
        "ctrl.zmp_cmd": np.c_[0.025 * s, 0.06 * s],
        "ctrl.zmp_meas": np.c_[0.022 * s, 0.055 * s],
        "ctrl.fz_ref_right": MG / 2 * (1 + s),
        "ctrl.fz_ref_left": MG / 2 * (1 - s),
        "ctrl.fz_meas_right": MG / 2 * (1 + 0.9 * s),
        "ctrl.fz_meas_left": MG / 2 * (1 - 0.9 * s),
        "ctrl.cop_ref_right": np.c_[0.01 * s, -0.085 + 0 * s],
        "ctrl.cop_ref_left": np.c_[0.01 * s, 0.085 + 0 * s],
        "ctrl.cop_meas_right": np.c_[0.012 * s, -0.085 + 0 * s],
        "ctrl.cop_meas_left": np.c_[0.012 * s, 0.085 + 0 * s],
        "truth.t": t,
        "truth.com": np.c_[0.01 * s, 0.02 * s, 0.78 + 0 * s],
        "truth.q": np.tile(q0[7:], (n, 1)),
        "truth.pelvis_pos": np.tile(base.translation, (n, 1)),
        "truth.pelvis_R": np.tile(base.rotation, (n, 1, 1)),
    }
    for foot, y in (("right", -0.085), ("left", 0.085)):
        log[f"truth.{foot}.force"] = np.tile([0.0, 0.0, MG / 2], (n, 1))
        log[f"truth.{foot}.cop"] = np.tile([0.0, y, 0.0], (n, 1))
    return log


def _is_png(path):
    with open(path, "rb") as fh:
        return fh.read(8) == b"\x89PNG\r\n\x1a\n"


def test_plot_run_writes_all_figures(tmp_path):
    import matplotlib.image as mpimg

    from sole_fem.ground import FlatGround

    log = _log()
    # Redraw from the npz, as `plot_run(read_npz(...))` is meant to be used.
    write_npz(tmp_path / "log.npz", log)
    paths = plots.plot_run(read_npz(tmp_path / "log.npz"), tmp_path / "fig", title="test", terrain=FlatGround())
    names = sorted(p.name for p in paths)
    assert names == ["fig8_cop.png", "fig8_grf.png", "fig8_zmp_com_x.png", "fig8_zmp_com_y.png", "snapshots.png"]
    for p in paths:
        assert _is_png(p)
        img = mpimg.imread(p)
        assert img.shape[0] > 300 and img.shape[1] > 500
        # Not a blank canvas: something was drawn.
        assert img[..., :3].std() > 0.01
    assert sorted(os.listdir(tmp_path / "fig")) == names  # no temporary files left


def test_foot_signal_is_the_controller_layout():
    from walking_control.controller import LOG_KEYS

    log = _log(5)
    np.testing.assert_allclose(plots.foot_signal(log, "fz_ref", "right"), log["ctrl.fz_ref_right"])
    np.testing.assert_allclose(plots.foot_signal(log, "cop_meas", "left"), log["ctrl.cop_meas_left"])
    for name in ("fz_ref", "fz_meas", "cop_ref", "cop_meas"):  # the names the figures read
        assert {f"{name}_right", f"{name}_left"} <= set(LOG_KEYS)
    assert plots.foot_signal({"ctrl.t": np.arange(5.0)}, "fz_ref", "right") is None
    with pytest.raises(ValueError, match="foot must be one of"):
        plots.foot_signal(log, "fz_ref", "R")


def test_snapshots_need_configurations_and_time(tmp_path):
    log = _log(5)
    del log["truth.q"]
    assert plots.plot_snapshots(log, tmp_path) is None
    with pytest.raises(ValueError, match="no ctrl.t"):
        plots.plot_fig8({"ctrl.com_ref": np.zeros((3, 2))}, tmp_path)
