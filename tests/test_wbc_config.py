"""The whole-body QP's settings (checked on creation) and its variables and limits."""

import numpy as np
import pinocchio as pin
import pytest

from walking_control.robot_model import build_pinocchio_model
from walking_control.wbc_config import WbcConfig, qp_variables


@pytest.fixture(scope="module")
def model():
    return build_pinocchio_model()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"k_com": 1.5}, "per-tick gain"),
        ({"dt": 0.0}, r"wbc.dt must be a positive finite number \(s\), got 0.0"),
        ({"w_foot": -1.0}, "finite weight >= 0"),
        ({"w_posture": 0.0, "w_damping": 0.0}, "positive definite"),
        ({"velocity_scale": 0.0}, "velocity_scale"),
        ({"position_margin": 0.3}, "position_margin"),
        ({"held_joint_prefixes": ("R_", "")}, "non-empty"),
        ({"max_iter": 0}, "max_iter"),
    ],
)
def test_bad_settings_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        WbcConfig(**kwargs)


def test_variables_are_the_free_flyer_and_the_joints_not_held(model):
    held = qp_variables(model, WbcConfig())
    every = qp_variables(model, WbcConfig(held_joint_prefixes=()))
    assert len(every.indices) == model.nv and every.locked == []
    assert len(held.indices) == 20  # free flyer 6 + legs 12 + chest 2
    assert held.indices[:6].tolist() == list(range(6)) and np.all(np.diff(held.indices) > 0)
    assert not any(n.startswith(WbcConfig().held_joint_prefixes) for n in held.active_joints)
    assert len(held.active_joints) + len(held.locked) == model.njoints - 2
    # the limits are the model's, in variable order
    j = held.indices[6:] - 6
    np.testing.assert_array_equal(held.q_lo, model.lowerPositionLimit[7:][j])
    np.testing.assert_array_equal(held.v_max, model.velocityLimit[6:][j])


def test_a_model_without_free_flyer_or_limits_is_refused(model):
    with pytest.raises(ValueError, match="free-flyer root joint"):
        qp_variables(pin.buildSampleModelManipulator(), WbcConfig())
    m = model.copy()
    v = m.velocityLimit.copy()
    v[8] = np.inf
    m.velocityLimit = v
    with pytest.raises(ValueError, match="finite velocity limits"):
        qp_variables(m, WbcConfig())
