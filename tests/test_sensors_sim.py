"""Simulated sensors: the F/T sensors report the sole's contact wrench; seeded noise."""

import numpy as np
import pytest

from cosim.sensors_sim import SensorNoise, SimulatedSensors, make_noise
from cosim.zyx_angles import rotation_zyx
from walking_control.robot_model import half_sitting_joints


def _cross(a, b):
    return np.cross(a, b)


def test_ft_transform_against_hand_computation():
    """Wrench at the sole origin (world) -> F/T frame origin, F/T axes."""
    rng = np.random.default_rng(5)
    R = rotation_zyx(0.3, -0.1, 0.05)
    p_sole = np.array([0.1, -0.08, 0.02])
    p_ft = p_sole + R @ np.array([0.0, 0.0, 0.093])
    w = rng.normal(size=6) * [5, 5, 200, 3, 3, 1]
    s = SimulatedSensors(None, 0)
    out = s.read(
        0.0,
        np.zeros(34),
        np.zeros(34),
        np.eye(3),
        np.zeros(3),
        [(R, p_ft), (R, p_ft)],
        [(R, p_sole), (R, p_sole)],
        np.stack([w, w]),
    )
    f_w, tau_sole = w[:3], w[3:]
    tau_ft = tau_sole + _cross(p_sole - p_ft, f_w)
    np.testing.assert_allclose(out.ft_right, np.r_[R.T @ f_w, R.T @ tau_ft], atol=1e-12)
    np.testing.assert_allclose(out.ft_left, out.ft_right)
    # and back: the moment about any point is consistent
    q_pt = np.array([0.3, 0.2, -0.1])
    m1 = R @ out.ft_right[3:] + _cross(p_ft - q_pt, R @ out.ft_right[:3])
    m2 = tau_sole + _cross(p_sole - q_pt, f_w)
    np.testing.assert_allclose(m1, m2, atol=1e-10)


def _reading(noise, seed):
    s = SimulatedSensors(noise, seed)
    R = np.eye(3)
    return s.read(
        0.1,
        np.full(34, 0.2),
        np.zeros(34),
        R,
        np.zeros(3),
        [(R, np.array([0, 0, 0.093]))] * 2,
        [(R, np.zeros(3))] * 2,
        np.array([[0, 0, 190.0, 0, 0, 0]] * 2),
    )


def test_noise_is_seeded():
    a = _reading(SensorNoise(), 7)
    b = _reading(SensorNoise(), 7)
    c = _reading(SensorNoise(), 8)
    for name in ("q", "dq", "imu_rotation", "imu_gyro", "ft_right", "ft_left"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert not np.array_equal(getattr(a, name), getattr(c, name))
    n = _reading(None, 7)
    np.testing.assert_array_equal(n.q, 0.2)
    np.testing.assert_array_equal(n.ft_right, [0, 0, 190.0, 0, 0, 0])
    z = _reading(SensorNoise.none(), 7)
    np.testing.assert_array_equal(z.q, n.q)
    np.testing.assert_array_equal(z.imu_rotation, np.eye(3))


def test_noise_statistics_and_bias():
    nz = make_noise("default", ft_force_bias=(1.0, -2.0, 3.0), encoder_bias=0.01)
    s = SimulatedSensors(nz, 3)
    R = np.eye(3)
    qs, fts = [], []
    for _ in range(2000):
        r = s.read(
            0.0,
            np.zeros(34),
            np.zeros(34),
            R,
            np.zeros(3),
            [(R, np.zeros(3))] * 2,
            [(R, np.zeros(3))] * 2,
            np.zeros((2, 6)),
        )
        qs.append(r.q)
        fts.append(r.ft_right)
    qs, fts = np.array(qs), np.array(fts)
    assert qs.mean() == pytest.approx(0.01, abs=1e-6)
    assert qs.std() == pytest.approx(nz.encoder_std, rel=0.05)
    np.testing.assert_allclose(fts[:, :3].mean(axis=0), [1.0, -2.0, 3.0], atol=0.05)
    np.testing.assert_allclose(fts[:, :3].std(axis=0), nz.ft_force_std, rtol=0.1)
    np.testing.assert_allclose(fts[:, 3:].std(axis=0), nz.ft_torque_std, rtol=0.1)


def test_noise_options_are_validated():
    with pytest.raises(ValueError, match="unknown; allowed: default, none"):
        make_noise("loud")
    with pytest.raises(ValueError, match="unknown noise option"):
        make_noise("default", encoder_sdt=1.0)
    with pytest.raises(ValueError, match="standard deviation"):
        SensorNoise(imu_gyro_std=-1.0)
    with pytest.raises(ValueError, match="3 finite numbers"):
        SensorNoise(ft_force_bias=(1.0, 2.0))
    with pytest.raises(ValueError, match="seed"):
        SimulatedSensors(None, -1)


@pytest.fixture(scope="module")
def standing():
    """Robot standing on the bed sole, noise-free sensors, 0.5 s after settling."""
    from cosim.simulation import Simulation

    sim = Simulation(sole="bed", noise=None)
    q0 = half_sitting_joints()
    sim.reset(q0)
    for _ in range(100):
        sim.advance(q0, 0.005)
    yield sim
    sim.close()


def test_ft_sensors_report_the_contact_wrench(standing):
    """Each F/T reading, moved back to the sole frame origin in world axes, is the
    simulator's contact wrench on that foot; together they carry the robot's weight,
    and their ZMP is under the COM (static standing)."""
    sim = standing
    s = sim.read_sensors()
    gt = sim.ground_truth()
    d = sim.robot.data
    zmp_num = np.zeros(2)
    fz_total = 0.0
    for foot, ft, name in (("right", s.ft_right, "r_ankle_ft"), ("left", s.ft_left, "l_ankle_ft")):
        M = d.oMf[sim.robot.frame_id(name)]
        f_w = M.rotation @ ft[:3]
        tau_ft_w = M.rotation @ ft[3:]
        p_sole = gt[foot]["sole_pos"]
        tau_sole = tau_ft_w + _cross(M.translation - p_sole, f_w)
        np.testing.assert_allclose(np.r_[f_w, tau_sole], gt[foot]["wrench"], atol=1e-9)
        # CoP on the ground plane z = 0 from the F/T reading alone
        dz = M.translation[2]
        cop = np.array(
            [
                M.translation[0] - (tau_ft_w[1] + dz * f_w[0]) / f_w[2],
                M.translation[1] - (dz * f_w[1] - tau_ft_w[0]) / f_w[2],
            ]
        )
        np.testing.assert_allclose(cop, gt[foot]["cop"][:2], atol=2e-4)
        zmp_num += f_w[2] * cop
        fz_total += f_w[2]
    assert fz_total == pytest.approx(sim.mass * 9.81, rel=1e-3)
    np.testing.assert_allclose(zmp_num / fz_total, gt["com"][:2], atol=1e-3)


def test_encoders_and_imu_are_the_true_state(standing):
    sim = standing
    s = sim.read_sensors()
    gt = sim.ground_truth()
    np.testing.assert_allclose(s.q, gt["q"], atol=1e-15)
    np.testing.assert_allclose(s.imu_rotation, gt["pelvis_R"], atol=1e-12)  # IMU aligned
    assert np.linalg.norm(s.imu_gyro) < 0.05
    s.validate(34)


def test_motor_side_encoders_do_not_see_the_joint_deflection():
    """With encoders="motor" the reading is the servo reference: under the robot's
    weight the knees deflect (link angle != command) but the encoders read the command."""
    from cosim.simulation import Simulation

    q0 = half_sitting_joints()
    sim = Simulation(sole="rigid", settle_time=0.3, encoders="motor")
    sim.reset(q0)
    sim.advance(q0, 0.005)
    s = sim.read_sensors()
    gt = sim.ground_truth()
    sim.close()
    knee = sim.joint_names.index("R_KNEE_P")
    np.testing.assert_allclose(s.q, q0, atol=1e-12)
    assert abs(gt["q"][knee] - q0[knee]) > 1e-3  # the link deflects by a few mrad
    with pytest.raises(ValueError, match="allowed: link, motor"):
        Simulation(sole="rigid", encoders="hall")
