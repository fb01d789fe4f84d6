"""cosim.perturbation: bounds, push timing and impulse, and what each factor does to a walk."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.perturbation import (
    PUSH_DURATION,
    PelvisPush,
    Perturbation,
    push_cycle,
    push_time,
    scaled_sole_model,
)
from cosim.scenario import load_scenario

G = 9.81


@pytest.mark.parametrize(
    "field, value, allowed",
    [
        ("payload", -1.0, "[0, 20] kg"),
        ("push_impulse", 101.0, "[0, 100] N·s"),
        ("sole_stiffness_scale", 0.0, "(0, 10]"),
        ("tp_scale", float("nan"), "(0, 10]"),
        ("joint_stiffness_scale", True, "(0, 10]"),
        ("stone_max", 0.2, "(0, 0.05] m"),
        ("push_phase", 1.5, '"ssp" or "dsp"'),
        ("push_phase", "swing", '"ssp" or "dsp"'),
    ],
)
def test_bad_values_are_one_line_errors(field, value, allowed):
    with pytest.raises(ValueError) as info:
        Perturbation(**{field: value})
    msg = str(info.value)
    assert msg.startswith(f"{field} = ") and allowed in msg and "\n" not in msg


def test_unknown_field_is_named():
    with pytest.raises(ValueError, match="perturbation 'mass' is unknown; allowed: stone_max, push_impulse"):
        Perturbation.from_dict({"mass": 1.0})


def test_nominal_changes_nothing():
    p = Perturbation()
    assert p.changes() == {} and p.push(load_scenario("paper_flat").build_plan()) is None
    sc = load_scenario("paper_gravel")
    assert p.apply_to_scenario(sc) is sc and p.controller_config(None) is None
    sm = sc.build_sole_model()
    assert scaled_sole_model(sm, 1.0) is sm


def test_push_phase_times_on_the_paper_plan():
    """Paper plan: hold 1 s, first transfer 2 s, then SSP 1 s / DSP 2 s per footstep; the
    push cycle is footstep 2's (n = 4): from 1 + 2 + (1 + 2) = 6 s, 3 s long."""
    plan = load_scenario("paper_flat").build_plan()
    assert push_cycle(plan) == pytest.approx((6.0, 1.0, 2.0))
    assert push_time(plan, "ssp") == pytest.approx(6.5)  # mid-swing
    assert push_time(plan, "dsp") == pytest.approx(8.0)  # middle of the next double support
    assert push_time(plan, 0.5) == pytest.approx(7.5)
    p = Perturbation(push_impulse=5.0, push_direction=90.0, push_phase="ssp").push(plan)
    assert p.t_start == pytest.approx(6.5 - PUSH_DURATION / 2) and p.duration == PUSH_DURATION
    np.testing.assert_allclose(p.force, [0.0, 50.0, 0.0], atol=1e-12)  # 5 N·s over 0.1 s, to the left
    np.testing.assert_allclose(p.impulse, [0.0, 5.0, 0.0], atol=1e-12)
    # the last footstep's cycle ends with the final transfer
    one = load_scenario("gravel_8_steps").build_plan()
    start, ssp, dsp = push_cycle(one)
    assert start == pytest.approx(1 + 2 + 3 * 3) and dsp == pytest.approx(2.0)


def test_push_force_over_steps_gives_the_exact_impulse():
    push = PelvisPush(t_start=0.1234, duration=0.1, force=(30.0, -40.0, 0.0))
    for h in (1e-3, 7e-4, 3.3e-3):
        t = np.arange(0.0, 0.5, h)
        total = sum(push.force_over(t0, h) * h for t0 in t)
        np.testing.assert_allclose(total, [3.0, -4.0, 0.0], rtol=1e-9)
    assert not push.force_over(0.3, 1e-3).any() and not push.force_over(0.0, 1e-3).any()


def test_scenario_changes_of_terrain_sensors_servos():
    sc = load_scenario("paper_gravel")
    p = Perturbation(stone_max=0.015, ft_bias=-7.5, joint_stiffness_scale=0.5)
    out = p.apply_to_scenario(sc)
    assert out.terrain == {**sc.terrain, "stone_max": 0.015}
    assert out.noise["ft_force_bias"] == (0.0, 0.0, -7.5)
    assert out.build_noise().ft_force_bias == (0.0, 0.0, -7.5)
    assert out.servo["full_torque_error"] == pytest.approx(0.02)  # half as stiff: 0.02 rad to full torque
    assert out.build_servo_gains().velocity_feedforward is False  # the scenario's other servo keys kept
    d = (
        out.build_terrain().gravel.diameters
        if hasattr(out.build_terrain(), "gravel")
        else out.build_terrain().diameters
    )
    assert d.max() <= 0.015 + 1e-12
    with pytest.raises(ValueError, match="stone_max needs a gravel terrain; .*paper_flat.toml is flat"):
        p.apply_to_scenario(load_scenario("paper_flat"))
    with pytest.raises(ValueError, match="stone_max = 0.005 m is below the scenario's stone_min = 0.01 m"):
        Perturbation(stone_max=0.005).apply_to_scenario(sc)


def test_tp_scale_scales_the_controller_tp_only():
    from walking_control.config import ControllerConfig

    base = ControllerConfig()
    cfg = Perturbation(tp_scale=1.3).controller_config(None)
    assert cfg.zmp_com.tp == pytest.approx(1.3 * base.zmp_com.tp)
    assert ControllerConfig().zmp_com.tp == base.zmp_com.tp  # the defaults are not touched
    cfg.validate()


def test_sole_stiffness_scale_scales_the_simulated_bed():
    from cosim.simulation import Simulation

    nominal = Simulation(sole="bed")
    soft = Simulation(sole="bed", sole_stiffness_scale=0.5)
    np.testing.assert_allclose(soft.sole.stiffness6(), 0.5 * nominal.sole.stiffness6(), rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(soft.sole.k_m, 0.5 * nominal.sole.k_m, rtol=1e-12)
    sm = nominal.sole_model
    scaled = scaled_sole_model(sm, 0.5)
    np.testing.assert_allclose(scaled.K6, 0.5 * sm.K6)
    np.testing.assert_allclose(scaled.delta0, 2.0 * sm.delta0)
    with pytest.raises(ValueError, match="sole_stiffness_scale is for a foam sole"):
        Simulation(sole="rigid", sole_stiffness_scale=0.5)


def test_payload_is_carried_by_the_simulated_robot_only():
    """3 kg on the torso: the soles carry (39 + 3) kg g standing; the servo gains are
    those of the unloaded robot."""
    from cosim.exudyn_robot import ExudynRobot
    from cosim.simulation import Simulation
    from walking_control.robot_model import half_sitting_joints

    sim = Simulation(sole="bed", payload=3.0)
    plain = ExudynRobot()
    assert sim.mass == pytest.approx(plain.mass + 3.0)
    np.testing.assert_array_equal(sim.robot.kp, plain.kp)
    np.testing.assert_array_equal(sim.robot.kd, plain.kd)
    q0 = half_sitting_joints()
    sim.reset(q0)
    for _ in range(100):
        sim.advance(q0, 0.005)
    gt = sim.ground_truth()
    fz = gt["right"]["force"][2] + gt["left"]["force"][2]
    sim.close()
    assert fz == pytest.approx((plain.mass + 3.0) * G, rel=5e-3)


def test_push_moves_the_standing_robot_its_way():
    """A 4 N·s push to the left (90°) on the standing robot: exactly that impulse is
    applied, not before its time; the COM sways left (and back: the robot stands on
    stiff servos), hardly forward."""
    from cosim.simulation import Simulation
    from walking_control.robot_model import half_sitting_joints

    push = PelvisPush(t_start=0.2, duration=0.1, force=(0.0, 40.0, 0.0))
    sim = Simulation(sole="bed", push=push)
    q0 = half_sitting_joints()
    sim.reset(q0)
    com = []
    for _ in range(100):  # 0.5 s
        com.append(sim.ground_truth()["com"])
        sim.advance(q0, 0.005)
    sim.close()
    np.testing.assert_allclose(sim.push_impulse_applied, [0.0, 4.0, 0.0], atol=1e-9)
    d = np.array(com) - com[40]
    assert np.abs(d[:41]).max() < 1e-5  # t <= 0.2 s: no push yet, the robot stands still
    k = int(np.argmax(d[:, 1]))
    assert d[k, 1] > 3e-3, f"COM swayed {d[k, 1] * 1e3:.2f} mm to the left"
    assert abs(d[k, 0]) < 0.2 * d[k, 1]
