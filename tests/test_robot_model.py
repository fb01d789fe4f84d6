"""The HRP-4-class robot model generated from its parameter table."""

import numpy as np
import pinocchio as pin
import pytest

from walking_control import robot_model as rm


@pytest.fixture(scope="module")
def table():
    return rm.load_robot_table()


@pytest.fixture(scope="module")
def model(table):
    return rm.build_pinocchio_model(table)


def test_mass_dof_and_joint_order(model):
    assert abs(pin.computeTotalMass(model) - 39.0) <= 0.1
    assert model.nq == 7 + 34 and model.nv == 6 + 34
    assert tuple(model.names[2:]) == rm.JOINT_NAMES  # names[0] universe, [1] root_joint


def test_com_height_in_half_sitting(model, table):
    q = rm.half_sitting_q(model, table)
    data = model.createData()
    com = pin.centerOfMass(model, data, q)
    assert 0.76 <= com[2] <= 0.80
    assert abs(com[1]) < 1e-9
    pin.framesForwardKinematics(model, data, q)
    for name in ("r_sole", "l_sole"):
        oMs = data.oMf[model.getFrameId(name)]
        assert abs(oMs.translation[2]) < 1e-12
        np.testing.assert_allclose(oMs.rotation, np.eye(3), atol=1e-12)
    y = [data.oMf[model.getFrameId(n)].translation[1] for n in ("r_sole", "l_sole")]
    assert y[0] == pytest.approx(-0.085) and y[1] == pytest.approx(0.085)


def test_stretched_leg_and_height(model):
    data = model.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    hip = data.oMf[model.getFrameId("r_thigh")].translation
    sole = data.oMf[model.getFrameId("r_sole")].translation
    assert hip[2] - sole[2] == pytest.approx(0.80, abs=0.01)
    hips = [data.oMf[model.getFrameId(n)].translation[1] for n in ("r_thigh", "l_thigh")]
    assert hips[1] - hips[0] == pytest.approx(0.17, abs=0.005)


def _mirror(q_joints, table):
    """Mirror a joint vector y -> -y: swap R/L, negate x/z-axis joints."""
    index = {n: i for i, n in enumerate(rm.JOINT_NAMES)}
    axes = {b.joint: b.axis for b in table.bodies if b.joint}
    out = np.empty_like(q_joints)
    for name, i in index.items():
        other = {"R": "L", "L": "R"}.get(name[0]) if name[1] == "_" else None
        src = index[other + name[1:]] if other else i
        out[i] = q_joints[src] * (-1.0 if axes[name] in ("x", "z") else 1.0)
    return out


def test_left_right_symmetry(model, table):
    rng = np.random.default_rng(0)
    data = model.createData()
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    for _ in range(5):
        qj = rng.uniform(lo, hi)
        q = pin.neutral(model)
        q[7:] = qj
        c = pin.centerOfMass(model, data, q).copy()
        q[7:] = _mirror(qj, table)
        cm = pin.centerOfMass(model, data, q)
        np.testing.assert_allclose(cm, c * [1, -1, 1], atol=1e-12)
        assert abs(c[1]) > 1e-4  # a random posture is not symmetric by itself


def test_frames_and_limits(model):
    data = model.createData()
    q = pin.randomConfiguration(model)
    q[:3] = [0.3, -0.2, 0.9]  # the free flyer's translation limits are unbounded
    pin.framesForwardKinematics(model, data, q)
    for side in "rl":
        ft = data.oMf[model.getFrameId(f"{side}_ankle_ft")]
        sole = data.oMf[model.getFrameId(f"{side}_sole")]
        ankle = data.oMi[model.getJointId(f"{side.upper()}_ANKLE_R")]
        np.testing.assert_allclose(ft.translation, ankle.translation, atol=1e-12)
        np.testing.assert_allclose(ft.actInv(sole).translation, [0, 0, -0.093], atol=1e-12)
    assert model.existFrame(rm.IMU_FRAME)
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)
    assert np.all(model.velocityLimit[6:] > 0) and np.all(model.effortLimit[6:] > 0)
    hs = rm.half_sitting_joints()
    assert np.all((lo <= hs) & (hs <= hi))
