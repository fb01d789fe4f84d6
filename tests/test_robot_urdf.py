"""The URDF generated from the robot table: the committed file is current and loads as
the same robot as the Pinocchio model."""

import numpy as np
import pinocchio as pin
import pytest

from walking_control import robot_model as rm
from walking_control import robot_urdf as ru


@pytest.fixture(scope="module")
def model():
    return rm.build_pinocchio_model(rm.load_robot_table())


def test_urdf_committed_equals_generated():
    assert ru.DEFAULT_URDF.read_text() == ru.urdf_string(rm.load_robot_table()), (
        "data/robots/hrp4_class.urdf is stale: run `softsole model --write-urdf data/robots/hrp4_class.urdf`"
    )


def test_urdf_loads_with_same_mass_com_and_frames(model):
    urdf = pin.buildModelFromUrdf(str(ru.DEFAULT_URDF), pin.JointModelFreeFlyer())
    assert pin.computeTotalMass(urdf) == pytest.approx(pin.computeTotalMass(model), abs=1e-9)
    rng = np.random.default_rng(1)
    d1, d2 = model.createData(), urdf.createData()
    for _ in range(3):
        q = pin.randomConfiguration(model)
        q[:3] = rng.normal(size=3)
        q2 = pin.neutral(urdf)
        q2[:7] = q[:7]
        for name in rm.JOINT_NAMES:
            q2[urdf.joints[urdf.getJointId(name)].idx_q] = q[model.joints[model.getJointId(name)].idx_q]
        np.testing.assert_allclose(pin.centerOfMass(urdf, d2, q2), pin.centerOfMass(model, d1, q), atol=1e-10)
        pin.framesForwardKinematics(model, d1, q)
        pin.framesForwardKinematics(urdf, d2, q2)
        names = [f.name for f in model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)]
        assert len(names) == 35 + 5  # every body and every operational frame
        for name in names:
            a, b = d1.oMf[model.getFrameId(name)], d2.oMf[urdf.getFrameId(name)]
            np.testing.assert_allclose(b.homogeneous, a.homogeneous, atol=1e-10, err_msg=name)
