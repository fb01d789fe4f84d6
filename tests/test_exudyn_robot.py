"""The Exudyn kinematic tree and the Pinocchio model are the same robot."""

import numpy as np
import pytest

from cosim.exudyn_robot import N_BASE, ExudynRobot


@pytest.fixture(scope="module")
def robot():
    return ExudynRobot()


def _random_config(robot, rng):
    lo = np.array([b.limits.lower for b in robot.table.bodies[1:]])
    hi = np.array([b.limits.upper for b in robot.table.bodies[1:]])
    q_e = np.empty(robot.n)
    q_e[0:3] = rng.uniform(-0.5, 0.5, 3) + [0, 0, 0.8]
    q_e[3:6] = rng.uniform(-0.6, 0.6, 3)
    q_e[N_BASE:] = rng.uniform(lo, hi)
    return q_e


def _exudyn_system(robot, q_e):
    import exudyn as exu
    import exudyn.itemInterface as eii

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    obj = robot.add_to(mbs, q_e)
    sensors = {}
    for f in robot.model.frames:
        if f.name in ("universe", "root_joint"):
            continue
        fr = robot.model.frames[robot.frame_id(f.name)]
        body = robot.model.frames[fr.parentFrame].name if fr.type.name == "OP_FRAME" else None
        # body frames: placement identity in their body; operational frames: offset
        tb = robot.table
        if body is None:
            if f.name not in robot.link_of_body:
                continue
            link, local = robot.link_of_body[f.name], np.zeros(3)
        else:
            tf = next(x for x in tb.frames if x.name == f.name)
            link, local = robot.link_of_body[tf.body], tf.origin
        sensors[f.name] = [
            mbs.AddSensor(
                eii.SensorKinematicTree(
                    objectNumber=obj,
                    linkNumber=link,
                    localPosition=[float(v) for v in local],
                    outputVariableType=ovt,
                    storeInternal=False,
                    writeToFile=False,
                )
            )
            for ovt in (exu.OutputVariableType.Position, exu.OutputVariableType.RotationMatrix)
        ]
    com_sensors = {
        b.name: mbs.AddSensor(
            eii.SensorKinematicTree(
                objectNumber=obj,
                linkNumber=robot.link_of_body[b.name],
                localPosition=[float(v) for v in b.com],
                outputVariableType=exu.OutputVariableType.Position,
                storeInternal=False,
                writeToFile=False,
            )
        )
        for b in robot.table.bodies
    }
    mbs.Assemble()
    return mbs, obj, sensors, com_sensors


def test_mass_matches_table(robot):
    assert robot.mass == pytest.approx(39.0, rel=1e-9)
    assert robot.n == 40 and len(robot.joint_names) == 34


def test_pinocchio_round_trip(robot):
    rng = np.random.default_rng(1)
    q_e = _random_config(robot, rng)
    v_e = rng.normal(size=robot.n)
    q, v = robot.to_pinocchio(q_e, v_e)
    q2, v2 = robot.from_pinocchio(q, v)
    np.testing.assert_allclose(q2, q_e, atol=1e-12)
    np.testing.assert_allclose(v2, v_e, atol=1e-10)


def test_frames_mass_and_com_agree_with_pinocchio(robot):
    """Every body frame and operational frame, total mass and COM, for random
    configurations: Exudyn's kinematic tree against Pinocchio."""
    import pinocchio as pin

    rng = np.random.default_rng(0)
    for _trial in range(4):
        q_e = _random_config(robot, rng)
        mbs, obj, sensors, com_sensors = _exudyn_system(robot, q_e)
        q = robot.to_pinocchio(q_e)
        pin.framesForwardKinematics(robot.model, robot.data, q)
        assert len(sensors) == 35 + 5
        for name, (s_pos, s_rot) in sensors.items():
            M = robot.data.oMf[robot.frame_id(name)]
            p_ex = np.array(mbs.GetSensorValues(s_pos))
            R_ex = np.array(mbs.GetSensorValues(s_rot)).reshape(3, 3)
            np.testing.assert_allclose(p_ex, M.translation, atol=1e-10, err_msg=name)
            np.testing.assert_allclose(R_ex, M.rotation, atol=1e-10, err_msg=name)
        # mass and COM from Exudyn's own link data and link poses
        kt = mbs.GetObject(obj)
        masses = np.array(kt["linkMasses"])
        lc = kt["linkCOMs"]
        coms = np.array([lc[i] for i in range(len(lc))])
        assert masses.sum() == pytest.approx(pin.computeTotalMass(robot.model), rel=1e-12)
        com = np.zeros(3)
        for b in robot.table.bodies:
            com += masses[robot.link_of_body[b.name]] * np.array(mbs.GetSensorValues(com_sensors[b.name]))
        com /= masses.sum()
        np.testing.assert_allclose(com, pin.centerOfMass(robot.model, robot.data, q), atol=1e-10)
        np.testing.assert_allclose(robot.com(q_e), com, atol=1e-10)
        np.testing.assert_allclose(coms[robot.link_of_body["pelvis"]], robot.table.bodies[0].com)


def test_gains_from_limits_and_inertia(robot):
    eff = np.array([b.limits.effort for b in robot.table.bodies[1:]])
    np.testing.assert_allclose(robot.kp, eff / 0.01)  # the default full_torque_error
    assert np.all(robot.kd > 0)
    np.testing.assert_allclose(robot.kd, 2 * np.sqrt(robot.kp * robot.joint_inertia))
