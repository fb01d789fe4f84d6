"""Kinematic spring-sole test plant: static balance, load sharing, unilateral contact."""

import numpy as np
import pinocchio as pin
import pytest

from sole_fem.model import SoleModel
from walking_control.kinematic_plant import KinematicPlant
from walking_control.robot_model import build_pinocchio_model, half_sitting_q
from walking_control.wbc import WholeBodyQP


@pytest.fixture(scope="module")
def setup():
    model = build_pinocchio_model()
    return model, half_sitting_q(model), SoleModel.default()


def _settle(plant, q, n=60):
    for k in range(n):
        s = plant.sensors(q, 0.005 * k)
    return s


def _world_wrench(model, q, s, plant):
    """Net force and the ZMP from the F/T readings (sensor frames → world)."""
    d = model.createData()
    pin.framesForwardKinematics(model, d, q)
    F = np.zeros(3)
    tau_O = np.zeros(3)
    for name, ft in (("r_ankle_ft", s.ft_right), ("l_ankle_ft", s.ft_left)):
        M = d.oMf[model.getFrameId(name)]
        f = M.rotation @ ft[:3]
        F += f
        tau_O += M.rotation @ ft[3:] + np.cross(M.translation, f)
    return F, tau_O


def test_standing_weight_is_carried_half_by_each_sole(setup):
    model, q, sole = setup
    plant = KinematicPlant(model, sole)
    s = _settle(plant, q)
    M = pin.computeTotalMass(model)
    assert s.ft_right[2] + s.ft_left[2] == pytest.approx(M * 9.81, rel=1e-6)
    assert s.ft_right[2] == pytest.approx(s.ft_left[2], rel=1e-6)  # symmetric robot
    # compression of each sole ≈ (M g / 2) / k_z, the body sinks by it
    assert plant.eps[2] == pytest.approx(-M * 9.81 / 2 / sole.K6[2, 2], rel=0.05)
    # static: the wrench passes through the COM's ground projection (ZMP = COM x, y)
    F, tau_O = _world_wrench(model, q, s, plant)
    com = pin.centerOfMass(model, model.createData(), q)
    zmp_x = -tau_O[1] / F[2] + 0.0  # moments at the world origin, ground plane z ≈ 0
    assert abs(zmp_x - com[0]) < 2e-3


def test_a_foot_pushed_down_takes_more_load_and_a_lifted_foot_none(setup):
    model, q0, sole = setup
    wbc = WholeBodyQP(model, q0)
    k = wbc.kinematics()
    XR = k["right"].copy()
    XR[2, 3] -= 0.001  # push the right sole 1 mm into its foam
    for _ in range(20):
        wbc.step(k["com"], XR, k["left"])
    plant = KinematicPlant(model, sole)
    s = _settle(plant, wbc.q)
    M = pin.computeTotalMass(model)
    assert s.ft_right[2] > s.ft_left[2] + 50.0
    assert s.ft_right[2] + s.ft_left[2] == pytest.approx(M * 9.81, rel=1e-3)
    XR = k["right"].copy()
    XR[2, 3] += 0.02  # lift the right foot 2 cm: single support on the left
    wbc = WholeBodyQP(model, q0)
    for _ in range(40):
        wbc.step(k["com"] + np.array([0.0, 0.085, 0.0]), XR, k["left"])
    plant = KinematicPlant(model, sole)
    s = _settle(plant, wbc.q)
    assert plant.contact == {"r": False, "l": True}
    np.testing.assert_allclose(s.ft_right, 0.0)
    assert s.ft_left[2] == pytest.approx(M * 9.81, rel=1e-3)
    assert np.all(np.isfinite(s.imu_rotation)) and np.all(np.isfinite(s.dq))
