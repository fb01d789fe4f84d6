"""The HRP-4-class robot model generated from its parameter table."""

import copy

import numpy as np
import pinocchio as pin
import pytest

from walking_control import robot_model as rm

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib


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


def test_mass_split_matches_comparable_humanoids(table):
    def share(pred):
        return sum(b.mass for b in table.bodies if pred(b.name)) / table.total_mass

    leg = ("hip", "thigh", "shank", "ankle", "foot")
    assert share(lambda n: n == "pelvis") == pytest.approx(0.16, abs=0.01)
    assert share(lambda n: n in ("chest_pitch_link", "torso", "neck_yaw_link", "head")) == pytest.approx(0.24, abs=0.01)
    assert share(lambda n: n.startswith("r_") and any(k in n for k in leg)) == pytest.approx(0.17, abs=0.01)
    assert share(lambda n: n.startswith("l_") and not any(k in n for k in leg)) == pytest.approx(0.13, abs=0.01)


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


def test_urdf_committed_equals_generated(table):
    assert rm.DEFAULT_URDF.read_text() == rm.urdf_string(table), (
        "data/robots/hrp4_class.urdf is stale: run `softsole model --write-urdf data/robots/hrp4_class.urdf`"
    )


def test_urdf_loads_with_same_mass_com_and_frames(model):
    urdf = pin.buildModelFromUrdf(str(rm.DEFAULT_URDF), pin.JointModelFreeFlyer())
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


def _raw():
    with open(rm.DEFAULT_TABLE, "rb") as fh:
        return tomllib.load(fh)


def test_negative_mass_is_a_clear_error():
    data = _raw()
    data["chain"][1]["segment"][2]["mass"] = -2.6
    with pytest.raises(rm.RobotTableError, match=r"thigh.*'mass' must be a positive number"):
        rm.parse_robot_table(data)


def test_missing_segment_is_a_clear_error():
    data = _raw()
    data["chain"][2]["segment"] = [s for s in data["chain"][2]["segment"] if s["name"] != "head"]
    with pytest.raises(rm.RobotTableError, match=r"missing segments \['head'\]"):
        rm.parse_robot_table(data)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d["chain"][1]["segment"][0].update(axis="w"), "'axis' must be"),
        (lambda d: d["chain"][1]["segment"][3]["limits"].update(lower=3.0), "lower < upper"),
        (lambda d: d["chain"][1]["segment"][0].update(parent="nowhere"), "not defined before"),
        (lambda d: d["foot"].update(length=0.0), "'length' must be a positive"),
        (lambda d: d["chain"][1]["segment"][1].update(box=[0.1, 0.1]), "'box' must be 3"),
        (lambda d: d.pop("sole"), r"missing section \[sole\]"),
    ],
)
def test_malformed_table_errors(edit, message):
    data = copy.deepcopy(_raw())
    edit(data)
    with pytest.raises(rm.RobotTableError, match=message):
        rm.parse_robot_table(data)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(rm.RobotTableError, match="robot table not found: .*nope.toml"):
        rm.load_robot_table(tmp_path / "nope.toml")
