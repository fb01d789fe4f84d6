"""Controller: the three modes on the paper's plan with the kinematic spring-sole plant,
the log, and bad input (NaN sensor, footstep beyond leg reach, bad mode)."""

import numpy as np
import pytest

from sole_fem.model import SoleModel
from walking_control.controller import BLOCKS, LOG_KEYS, Controller
from walking_control.kinematic_plant import KinematicPlant
from walking_control.wpg import FootstepPlan


@pytest.fixture(scope="module")
def sole():
    return SoleModel.default()


def _run(mode, sole):
    c = Controller(FootstepPlan.paper(), sole, mode)
    plant = KinematicPlant(c.model, sole)
    n = int(round(c.duration / c.dt)) + 1
    true_com, cmds = [], []
    for k in range(n):
        t = k * c.dt
        s = plant.sensors(c.q_command, t)
        true_com.append(plant.com.copy())
        cmds.append(c.step(s, t))
    return c, np.array(true_com), np.array(cmds)


@pytest.fixture(scope="module")
def runs(sole):
    return {m: _run(m, sole) for m in ("closed_loop", "open_loop", "rigid")}


@pytest.mark.parametrize("mode", ["closed_loop", "open_loop", "rigid"])
def test_modes_walk_the_paper_plan_and_the_com_follows(runs, mode):
    c, true_com, cmds = runs[mode]
    model = c.model
    assert np.all(np.isfinite(cmds))
    assert np.all(cmds >= model.lowerPositionLimit[7:] - 1e-9)
    assert np.all(cmds <= model.upperPositionLimit[7:] + 1e-9)
    L = c.log
    after = L["t"] > c.config.controller.startup_blend_time
    err = np.linalg.norm(true_com[after, :2] - L["com_ref"][after, :2], axis=1)
    assert err.max() < 5e-3
    assert np.linalg.norm(true_com[-1, :2] - c.final_com_ref[:2]) < 5e-3
    # the observer's COM agrees with the plant's true COM
    obs_err = np.linalg.norm(L["com_meas"][after, :2] - true_com[after, :2], axis=1)
    assert obs_err.max() < 2e-3
    assert c.finished(c.duration) and not c.finished(c.duration - 0.1)
    # the QP reaches its feet targets (first-order residual) to well under a millimetre
    assert np.nanmax(L["qp_res_right"]) < 1e-3 and np.nanmax(L["qp_res_left"]) < 1e-3


def test_force_feedback_and_offline_compensation_beat_rigid_tracking(runs):
    """On the spring-sole plant, the per-foot vertical force follows its target better
    with the admittance (closed loop) or the SoleModel compensation (open loop) than
    with rigid tracking."""
    err = {}
    for mode, (c, _, _) in runs.items():
        L = c.log
        err[mode] = np.mean(
            np.abs(L["fz_meas_right"] - L["fz_ref_right"]) + np.abs(L["fz_meas_left"] - L["fz_ref_left"])
        )
    assert err["closed_loop"] < 0.5 * err["rigid"]
    assert err["open_loop"] < 0.5 * err["rigid"]


def test_modes_use_their_blocks(runs, sole):
    c, _, _ = runs["rigid"]
    L = c.log
    assert np.all(L["offset_right"] == 0) and np.all(L["zmp_cmd"] == L["zmp_ref"])
    c, _, _ = runs["open_loop"]
    L = c.log
    assert np.all(L["zmp_cmd"] == L["zmp_ref"])
    # stance compensation = predicted compression under the planned load
    i = np.argmax(L["fz_ref_right"])
    kz = sole.K6[2, 2]
    assert L["offset_right"][i, 2] == pytest.approx(-L["fz_ref_right"][i] / kz, rel=0.05)
    c, _, _ = runs["closed_loop"]
    L = c.log
    assert np.abs(L["zmp_cmd"] - L["zmp_ref"]).max() > 1e-4  # the ZMP-COM feedback acts
    lim = np.asarray(c.config.admittance.offset_limit)
    assert np.all(np.abs(L["offset_right"]) <= lim + 1e-12)


def test_log_has_every_signal_one_row_per_tick(runs):
    c, _, cmds = runs["closed_loop"]
    L = c.log
    n = len(cmds)
    assert set(LOG_KEYS) <= set(L)
    for k, shape in LOG_KEYS.items():
        assert L[k].shape == (n,) + shape, k
    for b in BLOCKS:
        assert np.all(L[f"time_{b}_us"] >= 0)
    assert set(np.unique(L["phase"])) == {"dsp", "ssp"}
    np.testing.assert_allclose(L["q_cmd"], cmds)


def test_nan_sensor_is_bridged_never_commanded_and_logged(sole):
    """A NaN encoder is replaced by its last command, a NaN F/T by its last reading: the
    command stays finite, the tick is logged with the channel's flag and the event is
    recorded; a malformed reading (wrong shape) is still a clear error."""
    from walking_control.safety import FLAGS

    c = Controller(FootstepPlan.paper(), sole, "closed_loop")
    plant = KinematicPlant(c.model, sole)
    c.step(plant.sensors(c.q_command, 0.0), 0.0)
    s = plant.sensors(c.q_command, 0.005)
    s.q[5] = np.nan
    s.ft_left[:] = np.nan
    q = c.step(s, 0.005)
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(c.q_command))
    L = c.log
    assert int(L["sensor_flags"][1]) == FLAGS["encoders"] | FLAGS["ft_left"]
    assert np.all(np.isfinite(L["com_meas"][1])) and L["mode_code"][1] == 0  # bridged, still nominal
    assert any(e["event"] == "sensor_rejected" and "encoder(s) [5]" in e["reason"] for e in c.events)
    s = plant.sensors(c.q_command, 0.010)
    s.q = s.q[:10]
    with pytest.raises(ValueError, match="shape"):
        c.step(s, 0.010)


def test_footstep_beyond_leg_reach_is_rejected_at_construction(sole):
    plan = FootstepPlan.from_steps(2, step_length=0.30)  # allowed by the plan, not by the legs
    with pytest.raises(ValueError, match="beyond leg reach"):
        Controller(plan, sole)


def test_bad_arguments(sole):
    with pytest.raises(ValueError, match="mode must be one of"):
        Controller(FootstepPlan.paper(), sole, "fast")
    with pytest.raises(ValueError, match="FootstepPlan"):
        Controller([(0.1, 0.0)], sole)
    with pytest.raises(ValueError, match="SoleModel"):
        Controller(FootstepPlan.paper(), object())


@pytest.mark.parametrize("mode, ticks", [("open_loop", 1000), ("closed_loop", 300)])
def test_yawing_the_plan_leaves_joint_commands_unchanged(sole, mode, ticks):
    """The whole scene (plan, start-up stance, plant) yawed about the origin: every block
    is frame-invariant, so the joint commands are the same. open_loop: through the first
    step (5 s); closed_loop: the first 1.5 s only — its feedback through this quasi-static
    plant amplifies round-off differences later (1e-9 m of COM → 1e-6 N of target force).
    A *translation* of the plan is not tested here: the WPG's finite-horizon preview
    control is not exactly translation invariant (a few mm of COM after 0.5 s for a 1.4 m
    shift); the blocks downstream are (tests/test_wbc.py, tests/test_observer.py)."""
    cmds = []
    for start in ((0.0, 0.0, 0.0), (0.0, 0.0, 0.9)):
        plan = FootstepPlan.from_steps(4, 0.2 / 3, start=start)
        c = Controller(plan, sole, mode)
        plant = KinematicPlant(c.model, sole)
        cmds.append(np.array([c.step(plant.sensors(c.q_command, k * c.dt), k * c.dt) for k in range(ticks)]))
    np.testing.assert_allclose(cmds[1], cmds[0], atol=1e-6)
