"""The co-simulated robot standing and moving: end-to-end physics checks."""

import numpy as np
import pytest

from cosim.sensors_sim import SensorNoise
from cosim.simulation import Simulation
from walking_control.robot_model import half_sitting_joints

G = 9.81


def _measured_fz(sim, s):
    """Total vertical force from the two F/T readings (world z) [N]."""
    d = sim.robot.data
    fz = 0.0
    for ft, name in ((s.ft_right, "r_ankle_ft"), (s.ft_left, "l_ankle_ft")):
        fz += (d.oMf[sim.robot.frame_id(name)].rotation @ ft[:3])[2]
    return fz


def _stand(sole, seconds=5.0):
    sim = Simulation(sole=sole, noise=SensorNoise(), seed=1)
    q0 = half_sitting_joints()
    sim.reset(q0)
    rows = []
    for _ in range(int(round(seconds / 0.005))):
        s = sim.read_sensors()
        gt = sim.ground_truth()
        rows.append(
            (
                gt["t"],
                gt["com"],
                _measured_fz(sim, s),
                gt["non_sole_contact"],
                gt["pelvis_pos"][2],
                gt["servo_saturated"],
            )
        )
        sim.advance(q0, 0.005)
    sim.close()
    t = np.array([r[0] for r in rows])
    return dict(
        sim=sim,
        t=t,
        com=np.array([r[1] for r in rows]),
        fz=np.array([r[2] for r in rows]),
        other=np.array([r[3] for r in rows]),
        pelvis_z=np.array([r[4] for r in rows]),
        sat=np.array([r[5] for r in rows]),
    )


@pytest.fixture(scope="module", params=["bed", "rigid"])
def standing(request):
    return request.param, _stand(request.param)


def test_standing_five_seconds(standing):
    """Servos holding half-sitting for 5 s on flat ground: COM drift < 5 mm and the
    F/T sensors' total vertical force = M g within 2 % at every 5 ms tick."""
    sole, r = standing
    sim = r["sim"]
    assert r["t"][-1] == pytest.approx(5.0 - 0.005, abs=1e-9)
    drift = np.linalg.norm(r["com"] - r["com"][0], axis=1)
    assert drift.max() < 5e-3, f"{sole}: COM drift {drift.max() * 1e3:.2f} mm"
    Mg = sim.mass * G
    err = np.abs(r["fz"] / Mg - 1.0)
    assert err.max() < 0.02, f"{sole}: vertical force off by {err.max() * 100:.2f} %"
    assert not r["other"].any()
    assert np.ptp(r["pelvis_z"]) < 1e-3
    assert r["sat"].max() == 0  # standing needs no saturated servo
    # COM height: the model's half-sitting COM above the soles (0.78 m), plus the
    # foam's thickness (bed: 20 mm) less the static compression of the contact springs
    # under half the weight each (bed 0.31 mm, rigid 0.02 mm); what remains is the
    # servos' sag under gravity (measured 0.16-0.17 mm)
    from walking_control.robot_model import robot_summary

    compression = 0.5 * Mg / sim.sole.k_n.sum()
    expected = robot_summary()["com_height_half_sitting_m"] + sim.sole.thickness - compression
    assert sim.sole.thickness == (0.02 if sole == "bed" else 0.0)
    assert r["com"][-1, 2] == pytest.approx(expected, abs=5e-4)


def test_bad_inputs_are_clear_errors():
    with pytest.raises(ValueError, match="unknown; allowed: bed, rigid"):
        Simulation(sole="marshmallow")
    with pytest.raises(ValueError, match="step_size"):
        Simulation(sole="rigid", step_size=0.1)
    sim = Simulation(sole="rigid", settle_time=0.0)
    with pytest.raises(ValueError, match="reset"):
        sim.advance(half_sitting_joints())
    with pytest.raises(ValueError, match="34 finite joint angles"):
        sim.reset(np.zeros(12))
    sim.reset(half_sitting_joints())
    with pytest.raises(ValueError, match="34 finite joint angles"):
        sim.advance(np.full(34, np.nan))
    with pytest.raises(ValueError, match="multiple of the step size"):
        sim.advance(half_sitting_joints(), 0.0025 + 1e-4)
    sim.close()


@pytest.fixture(scope="module")
def moving():
    """Rigid soles; the right arm swings, a finger is commanded far beyond what
    its torque limit can follow within the run."""
    sim = Simulation(sole="rigid", settle_time=0.5)
    q0 = half_sitting_joints()
    sim.reset(q0, base_xy_yaw=(0.3, -0.1, 0.4))
    names = sim.joint_names
    i_sh = names.index("R_SHOULDER_P")
    i_f = names.index("L_HAND_J0")
    log = []
    # 0.5 s of swing, then 0.7 s holding the last command: on rigid soles the stiff
    # servos pass the arm's reaction to the feet, which rock heel-to-toe for ~0.5 s
    for k in range(240):
        t = min((k + 1) * 0.005, 0.5)
        q = q0.copy()
        q[i_sh] = q0[i_sh] - 0.4 * np.sin(np.pi * t / 0.5) ** 2
        q[i_f] = 0.5
        sim.advance(q, 0.005)
        gt = sim.ground_truth()
        log.append((q.copy(), gt["q"].copy(), sim.robot.last_servo_torque.copy(), sim.robot.saturated.copy()))
    yield sim, log, i_sh, i_f
    sim.close()


def test_reset_places_the_feet(moving):
    sim, *_ = moving
    gt = sim.ground_truth()
    mid = 0.5 * (gt["right"]["sole_pos"] + gt["left"]["sole_pos"])
    np.testing.assert_allclose(mid[:2], [0.3, -0.1], atol=2e-3)
    assert abs(mid[2]) < 1e-3  # rigid soles on z = 0
    x_axis = gt["right"]["sole_R"][:, 0]
    assert np.arctan2(x_axis[1], x_axis[0]) == pytest.approx(0.4, abs=5e-3)
    assert gt["right"]["n_contacts"] > 50 and gt["left"]["n_contacts"] > 50


def test_servos_track_and_respect_torque_limits(moving):
    sim, log, i_sh, i_f = moving
    q_cmd = np.array([r[0] for r in log])
    q = np.array([r[1] for r in log])
    tau = np.array([r[2] for r in log])
    sat = np.array([r[3] for r in log])
    # the shoulder follows its 0.4 rad swing (lag: one control period of target
    # interpolation plus the inertia and gravity of the arm on a 4000 N·m/rad servo)
    err = np.abs(q[:, i_sh] - q_cmd[:, i_sh])
    assert err.max() < 0.05
    assert err.max() > 1e-3  # it is a real servo, not a kinematic update
    assert abs(q[-1, i_sh] - q_cmd[-1, i_sh]) < 0.005
    # the finger's step of 0.5 rad saturates its servo, never beyond its effort
    effort = sim.robot.effort
    assert sat[:, i_f].any()
    assert np.all(np.abs(tau) <= effort + 1e-9)
    assert q[-1, i_f] == pytest.approx(0.5, abs=0.02)  # and it gets there


def test_standing_on_gravel_bed_sole():
    from sole_fem.ground import GravelGround

    sim = Simulation(sole="bed", terrain=GravelGround(seed=2, extent=(-0.3, 0.3, -0.25, 0.25)), settle_time=1.0)
    q0 = half_sitting_joints()
    sim.reset(q0)
    fz = []
    for _ in range(60):
        sim.advance(q0, 0.005)
        gt = sim.ground_truth()
        fz.append(gt["right"]["force"][2] + gt["left"]["force"][2])
        assert not gt["non_sole_contact"]
    sim.close()
    assert np.mean(fz) == pytest.approx(sim.mass * G, rel=0.02)
    # on stones only part of the bed touches
    n = gt["right"]["n_contacts"] + gt["left"]["n_contacts"]
    assert 4 < n < 2 * sim.sole.n_points


def test_worker_thread_stops_with_the_simulation():
    """The Exudyn worker thread ends on close(), on reset(), and when a dropped
    Simulation is garbage collected."""
    import gc
    import weakref

    q0 = half_sitting_joints()
    sim = Simulation(sole="rigid", settle_time=0.05)
    sim.reset(q0)
    first = sim._worker
    sim.reset(q0)  # the first run's worker is stopped
    second = sim._worker
    assert first is not second and not first.is_alive() and second.is_alive()
    assert first.name == second.name == "softsole-exudyn"
    sim.advance(q0, 0.005)
    assert sim.t == pytest.approx(0.005)
    sim.close()
    assert not second.is_alive()
    sim.reset(q0)
    third = sim._worker
    ref = weakref.ref(sim)
    del sim
    gc.collect()
    third.join(timeout=10.0)
    assert ref() is None and not third.is_alive()
