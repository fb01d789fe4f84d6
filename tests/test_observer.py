"""Observer: anchored base, COM, velocity filter, per-foot CoP/μ and ZMP from F/T sensors."""

import math

import numpy as np
import pinocchio as pin
import pytest

from sole_fem.geometry import rot_z
from sole_fem.model import mu_of_wrench
from walking_control.observer import Observer, ObserverConfig
from walking_control.observer_kernels import SLOTS
from walking_control.robot_model import build_pinocchio_model, half_sitting_q
from walking_control.sensors import SensorReadings

H = 0.02  # sole thickness (ground plane below the sole frame)


@pytest.fixture(scope="module")
def model():
    return build_pinocchio_model()


def _frames(model, q):
    d = model.createData()
    pin.framesForwardKinematics(model, d, q)

    def get(n):
        return d.oMf[model.getFrameId(n)]

    return {n: get(n) for n in ("r_sole", "l_sole", "r_ankle_ft", "l_ankle_ft", "pelvis_imu")}, d


def _ft(M_ft, g_W, f_W):
    """Sensor reading for a point force f_W applied at ground point g_W (world)."""
    f = M_ft.rotation.T @ f_W
    tau = M_ft.rotation.T @ np.cross(g_W - M_ft.translation, f_W)
    return np.concatenate([f, tau])


def _sensors(model, q, t, contacts):
    """contacts: {'r': (g_W, f_W), 'l': ...}; missing foot = unloaded."""
    fr, _ = _frames(model, q)
    ft = {}
    for s in "rl":
        if s in contacts:
            ft[s] = _ft(fr[f"{s}_ankle_ft"], *contacts[s])
        else:
            ft[s] = np.zeros(6)
    return SensorReadings(
        t=t,
        q=q[7:].copy(),
        dq=np.zeros(34),
        imu_rotation=fr["pelvis_imu"].rotation.copy(),
        imu_gyro=np.zeros(3),
        ft_right=ft["r"],
        ft_left=ft["l"],
    )


def _scene(model, yaw=0.0, shift=(0.0, 0.0, 0.0), bend=0.05):
    q = half_sitting_q(model)
    T = pin.SE3(rot_z(yaw), np.array(shift, dtype=float))
    q[:7] = pin.SE3ToXYZQUAT(T * pin.XYZQUATToSE3(q[:7]))
    q[7 + 2] += bend  # a non-trivial posture: bend the right hip a bit (tilts that foot)
    return q


@pytest.mark.parametrize("yaw, shift", [(0.0, (0, 0, 0)), (0.8, (1.2, -0.7, 0.1))])
def test_base_com_and_cops_are_recovered(model, yaw, shift):
    q = _scene(model, yaw, shift)
    fr, d = _frames(model, q)
    com_true = pin.centerOfMass(model, model.createData(), q)
    aR, aL = fr["r_sole"].translation, fr["l_sole"].translation
    # ground points: on the plane H below each sole frame, off-centre, with shear
    gR = fr["r_sole"].act(np.array([0.03, -0.01, -H]))
    gL = fr["l_sole"].act(np.array([-0.02, 0.015, -H]))
    fR = np.array([4.0, -3.0, 150.0])
    fL = np.array([-2.0, 5.0, 230.0])
    obs = Observer(model).update(_sensors(model, q, 0.0, {"r": (gR, fR), "l": (gL, fL)}), aR, aL)
    np.testing.assert_allclose(obs.q[:3], q[:3], atol=1e-10)
    np.testing.assert_allclose(obs.com, com_true, atol=1e-10)
    np.testing.assert_allclose(obs.cop_world[0], gR[:2], atol=1e-10)
    np.testing.assert_allclose(obs.cop_world[1], gL[:2], atol=1e-10)
    fz_sole = [(fr["r_sole"].rotation.T @ fR)[2], (fr["l_sole"].rotation.T @ fL)[2]]
    np.testing.assert_allclose(obs.fz, fz_sole, atol=1e-9)  # normal force, sole frame
    # the tilted right sole puts the CoPs at different heights: the ZMP is where the
    # horizontal moments vanish on the plane at the force-weighted CoP height
    h = (fR[2] * gR[2] + fL[2] * gL[2]) / (fR[2] + fL[2])
    p = np.array([obs.zmp[0], obs.zmp[1], h])
    tau = np.cross(gR - p, fR) + np.cross(gL - p, fL)
    assert abs(tau[0]) < 1e-9 and abs(tau[1]) < 1e-9
    assert obs.zmp_valid and obs.contact.all()
    assert obs.weight_right == pytest.approx(fz_sole[0] / sum(fz_sole))
    # μ: the wrench at the sole-frame origin (top face), sole frame, as SoleModel defines it
    for i, (s, g, f) in enumerate((("r_sole", gR, fR), ("l_sole", gL, fL))):
        M = fr[s]
        f_s = M.rotation.T @ f
        tau_s = M.rotation.T @ np.cross(g - M.translation, f)
        np.testing.assert_allclose(obs.mu[i], mu_of_wrench(np.concatenate([f_s, tau_s])), atol=1e-9)


def test_zmp_on_flat_ground_is_the_force_weighted_cop_mean(model):
    q = _scene(model, bend=0.0)
    fr, _ = _frames(model, q)
    gR = fr["r_sole"].act(np.array([0.05, 0.02, -H]))
    gL = fr["l_sole"].act(np.array([-0.04, -0.01, -H]))
    fR, fL = np.array([10.0, 3.0, 100.0]), np.array([-10.0, 2.0, 300.0])
    obs = Observer(model).update(
        _sensors(model, q, 0.0, {"r": (gR, fR), "l": (gL, fL)}), fr["r_sole"].translation, fr["l_sole"].translation
    )
    zmp = (fR[2] * gR[:2] + fL[2] * gL[:2]) / (fR[2] + fL[2])
    np.testing.assert_allclose(obs.zmp, zmp, atol=1e-10)
    # the sole-frame CoP of μ is on the top face: shear moves it by H·F_t/F_z
    np.testing.assert_allclose(obs.mu[0, 3], 0.05 + H * fR[0] / fR[2], atol=1e-10)
    np.testing.assert_allclose(obs.mu[0, 4], 0.02 + H * fR[1] / fR[2], atol=1e-10)


def test_anchor_blends_by_weight_and_does_not_jump(model):
    q = _scene(model, bend=0.0)
    fr, _ = _frames(model, q)
    aR = fr["r_sole"].translation.copy()
    aL = fr["l_sole"].translation + np.array([0.01, 0.0, 0.0])  # inconsistent by 1 cm
    ob = Observer(model)
    gR = fr["r_sole"].act(np.array([0, 0, -H]))
    gL = fr["l_sole"].act(np.array([0, 0, -H]))
    bases = []
    for k, w in enumerate(np.linspace(1.0, 0.0, 201)):
        c = {}
        if w > 0:
            c["r"] = (gR, np.array([0, 0, 380.0 * w]))
        if w < 1:
            c["l"] = (gL, np.array([0, 0, 380.0 * (1 - w)]))
        obs = ob.update(_sensors(model, q, 0.005 * k, c), aR, aL)
        # below the contact threshold the force still counts for the weight
        assert obs.weight_right == pytest.approx(w, abs=1e-12)
        np.testing.assert_allclose(obs.q[:3], q[:3] + (1 - w) * np.array([0.01, 0, 0]), atol=1e-12)
        bases.append(obs.q[0])
    assert np.max(np.abs(np.diff(bases))) <= 0.01 / 200 + 1e-12


def test_velocity_low_pass_has_the_stated_cutoff(model):
    cfg = ObserverConfig(velocity_cutoff_hz=10.0, velocity_source="difference")
    ob = Observer(model, cfg)
    q = _scene(model)
    fr, _ = _frames(model, q)
    v = np.array([0.1, -0.05, 0.02])
    alpha = 1 - math.exp(-2 * math.pi * 10.0 * 0.005)
    for k in range(60):
        shift = v * 0.005 * k
        qk = q.copy()
        qk[:3] += shift
        s = _sensors(
            model,
            qk,
            0.005 * k,
            {
                "r": (fr["r_sole"].act(np.array([0, 0, -H])) + shift, np.array([0, 0, 190.0])),
                "l": (fr["l_sole"].act(np.array([0, 0, -H])) + shift, np.array([0, 0, 190.0])),
            },
        )
        obs = ob.update(s, fr["r_sole"].translation + shift, fr["l_sole"].translation + shift)
        np.testing.assert_allclose(obs.comd, v * (1 - (1 - alpha) ** k), atol=1e-9)


def _stance_scene(model, qj, X_W_sole, sole="r_sole"):
    """Configuration with joints qj whose ``sole`` frame sits at X_W_sole."""
    q = pin.neutral(model)
    q[7:] = qj
    d = model.createData()
    pin.framesForwardKinematics(model, d, q)
    X_base_sole = d.oMf[model.getFrameId(sole)]
    q[:7] = pin.SE3ToXYZQUAT(X_W_sole * X_base_sole.inverse())
    return q


# the stance foot alone anchored (single support) or both anchored with the other unloaded
@pytest.mark.parametrize("stance, both_anchored", [("r", True), ("r", False), ("l", True), ("l", False)])
def test_kinematic_com_velocity_matches_the_motion_with_the_stance_foot_fixed(model, stance, both_anchored):
    rng = np.random.default_rng(7)
    q0 = half_sitting_q(model)
    X_W_sole = pin.SE3(rot_z(0.3), np.array([0.2, -0.1, 0.0]))
    qdot = np.zeros(34)
    qdot[:14] = rng.normal(scale=0.3, size=14)  # legs and chest move
    qdot[14:] = rng.normal(scale=0.1, size=20)
    t, h = 0.4, 1e-6

    def qj(tt):
        return q0[7:] + qdot * tt

    sole, other = f"{stance}_sole", ("l_sole" if stance == "r" else "r_sole")
    qs = {tt: _stance_scene(model, qj(tt), X_W_sole, sole) for tt in (t - h, t, t + h)}
    com = {tt: pin.centerOfMass(model, model.createData(), q) for tt, q in qs.items()}
    v_true = (com[t + h] - com[t - h]) / (2 * h)
    R = {tt: pin.XYZQUATToSE3(q[:7]).rotation for tt, q in qs.items()}
    gyro = np.asarray(pin.log3(R[t - h].T @ R[t + h])) / (2 * h)  # pelvis = IMU frame here
    fr, _ = _frames(model, qs[t])
    g = fr[sole].act(np.array([0, 0, -H]))
    s = _sensors(model, qs[t], t, {stance: (g, np.array([0, 0, 380.0]))})
    s.dq = qdot.copy()
    s.imu_gyro = gyro
    anchors = {sole: X_W_sole.translation, other: fr[other].translation}
    anchored = (True, True) if both_anchored else ((True, False) if stance == "r" else (False, True))
    ob = Observer(model)
    obs = ob.update(s, anchors["r_sole"], anchors["l_sole"], anchored=anchored)
    assert obs.weight_right == (1.0 if stance == "r" else 0.0)
    np.testing.assert_allclose(obs.com, com[t], atol=1e-10)
    np.testing.assert_allclose(obs.comd_raw, v_true, atol=1e-6)
    assert np.linalg.norm(v_true) > 0.05  # a real motion
    np.testing.assert_allclose(obs.comd, obs.comd_raw)  # first tick: filter starts at it
    # the low-pass then moves by α of the difference
    s2 = _sensors(model, qs[t], t + 0.005, {stance: (g, np.array([0, 0, 380.0]))})
    s2.dq = np.zeros(34)
    s2.imu_gyro = np.zeros(3)
    o2 = ob.update(s2, anchors["r_sole"], anchors["l_sole"], anchored=anchored)
    alpha = 1 - math.exp(-2 * math.pi * 10.0 * 0.005)
    np.testing.assert_allclose(o2.comd_raw, 0.0, atol=1e-12)
    np.testing.assert_allclose(o2.comd, (1 - alpha) * obs.comd_raw, atol=1e-12)


def _level_two_foot_contact(model):
    """Level soles, both feet loaded (250 N right, 130 N left, CoPs off centre): the
    configuration, the contacts for ``_sensors`` and the soles' positions as anchors."""
    q = _scene(model, bend=0.0)
    fr, _ = _frames(model, q)
    gR, gL = fr["r_sole"].act(np.array([0.01, 0.0, -H])), fr["l_sole"].act(np.array([0.0, 0.02, -H]))
    contacts = {"r": (gR, np.array([3.0, 0.0, 250.0])), "l": (gL, np.array([0.0, -2.0, 130.0]))}
    return q, contacts, fr["r_sole"].translation, fr["l_sole"].translation


def test_read_then_estimate_is_update(model):
    q, contacts, aR, aL = _level_two_foot_contact(model)
    a, b = Observer(model), Observer(model)
    for k in range(3):
        s = _sensors(model, q, 0.005 * k, contacts)
        fz = a.read(s)
        assert fz == b.foot_forces(s.ft_right, s.ft_left)
        np.testing.assert_allclose(fz, [250.0, 130.0], atol=1e-9)  # level soles here
        oa, ob_ = a.estimate(aR, aL), b.update(s, aR, aL)
        for name in ("q", "com", "comd", "zmp", "mu", "cop_world", "wrench_sole", "p_sole", "anchors"):
            assert np.array_equal(getattr(oa, name), getattr(ob_, name)), name
    with pytest.raises(RuntimeError, match="read"):
        a.estimate(aR, aL)  # a tick is completed once
    # every array of the observation is its slots of the tick's row
    for name, (i, j) in SLOTS.items():
        if hasattr(oa, name) and name not in ("zmp", "zmp_valid"):  # zmp: held when not valid
            value = np.asarray(getattr(oa, name), dtype=float)
            assert np.shares_memory(value, oa.row) or name == "contact", name
            assert value.ravel().tolist() == oa.row[i:j].tolist(), name


def test_a_bad_anchor_leaves_the_observer_as_it_was(model):
    q = _scene(model)
    fr, _ = _frames(model, q)
    g = fr["r_sole"].act(np.array([0.0, 0.0, -H]))
    aR, aL = fr["r_sole"].translation, fr["l_sole"].translation
    a, b = Observer(model), Observer(model)
    s = _sensors(model, q, 0.0, {"r": (g, np.array([0, 0, 380.0]))})
    s.dq = np.full(34, 0.1)
    with pytest.raises(ValueError, match="anchors"):
        a.update(s, aR, np.array([0.0, np.nan, 0.0]))
    oa, ob_ = a.update(s, aR, aL), b.update(s, aR, aL)
    assert oa.weight_right == ob_.weight_right == 1.0
    assert np.array_equal(oa.comd, ob_.comd) and np.array_equal(oa.com, ob_.com)
    # reset forgets the filter: the next tick is a first one again
    s2 = _sensors(model, q, 0.005, {"r": (g, np.array([0, 0, 380.0]))})
    s2.dq = np.full(34, -0.2)
    a.update(s2, aR, aL)
    a.reset()
    oa, oc = a.update(s2, aR, aL), Observer(model).update(s2, aR, aL)
    assert np.array_equal(oa.comd, oc.comd) and not np.array_equal(oa.comd, ob_.comd)


def test_unloaded_feet_keep_the_last_zmp_and_report_no_contact(model):
    q = _scene(model)
    fr, _ = _frames(model, q)
    ob = Observer(model)
    g = fr["r_sole"].act(np.array([0.02, 0.0, -H]))
    o1 = ob.update(
        _sensors(model, q, 0.0, {"r": (g, np.array([0, 0, 380.0]))}), fr["r_sole"].translation, fr["l_sole"].translation
    )
    assert o1.contact.tolist() == [True, False] and o1.zmp_valid
    np.testing.assert_allclose(o1.mu[1], 0.0)
    o2 = ob.update(_sensors(model, q, 0.005, {}), fr["r_sole"].translation, fr["l_sole"].translation)
    assert not o2.zmp_valid and not o2.contact.any()
    np.testing.assert_allclose(o2.zmp, o1.zmp)
    assert o2.weight_right == 1.0  # last weight kept
    assert np.all(np.isfinite(o2.com)) and np.all(np.isfinite(o2.mu))


def test_non_finite_sensor_is_a_clear_error(model):
    q = _scene(model)
    fr, _ = _frames(model, q)
    s = _sensors(model, q, 0.0, {})
    s.ft_left[2] = np.nan
    with pytest.raises(ValueError, match="ft_left"):
        Observer(model).update(s, fr["r_sole"].translation, fr["l_sole"].translation)
    s = _sensors(model, q, 0.0, {})
    with pytest.raises(ValueError, match="anchors"):
        Observer(model).update(s, np.array([np.inf, 0, 0]), fr["l_sole"].translation)
    with pytest.raises(ValueError, match="velocity_cutoff_hz"):
        Observer(model, ObserverConfig(velocity_cutoff_hz=0.0))
    with pytest.raises(ValueError, match="velocity_source"):
        Observer(model, ObserverConfig(velocity_source="guess"))


def test_read_of_the_guards_readings_skips_no_finiteness_check(model):
    """``read(s, checked=True)`` (the ``SensorGuard``'s readings) gives what ``read(s)``
    gives, and a non-finite reading still raises the clear error."""
    q, contacts, aR, aL = _level_two_foot_contact(model)
    a, b = Observer(model), Observer(model)
    for k in range(3):
        s = _sensors(model, q, 0.005 * k, contacts)
        assert a.read(s, checked=True) == b.read(s)
        oa, ob_ = a.estimate(aR, aL), b.estimate(aR, aL)
        assert oa.row.tolist() == ob_.row.tolist()
        assert b.update(s, aR, aL, checked=True).row.tolist() == a.update(s, aR, aL).row.tolist()
    s = _sensors(model, q, 0.02, contacts)
    s.dq[3] = np.inf
    with pytest.raises(ValueError, match="dq"):
        a.read(s, checked=True)
