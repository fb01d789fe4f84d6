"""The flexible soles in the walking co-simulation (``Simulation(sole="ffrf")`` and
``sole="modal"``): the robot standing and walking on two FEM foam bodies, the modal
sole cross-validated against the exact FFRF body and the bed sole."""

import numpy as np
import pytest

from cosim.simulation import GRAVITY, Simulation

STAND_TIME = 3.0  # s, after 1 s of settling


def _stand(sole):
    from walking_control.robot_model import half_sitting_joints

    sim = Simulation(sole=sole, settle_time=1.0)
    qj = half_sitting_joints()
    sim.reset(qj)
    g0 = sim.ground_truth()
    s0 = sim.read_sensors()
    for _ in range(int(round(STAND_TIME / 0.005))):
        sim.advance(qj, 0.005)
    g1 = sim.ground_truth()
    s1 = sim.read_sensors()
    pen = max(float(s.bottom_penetration(sim.mbs).max()) for s in sim.ffrf_soles)
    m_soles = sum(s.mass for s in sim.ffrf_soles)
    if sole == "ffrf":  # the FEM's foam mass is the FFRF body's
        assert all(s.mass == pytest.approx(s.cms.totalMass, rel=1e-12) for s in sim.ffrf_soles)
    return {"sim": sim, "g0": g0, "g1": g1, "s0": s0, "s1": s1, "pen": pen, "m_soles": m_soles}


@pytest.fixture(scope="module")
def standing():
    out = _stand("ffrf")
    yield out
    out["sim"].close()


@pytest.fixture(scope="module")
def standing_modal():
    out = _stand("modal")
    yield out
    out["sim"].close()


def test_modal_standing_matches_ffrf(standing, standing_modal):
    """The robot standing 3 s on each kind: per-foot load and the foam's compression
    within 2 %, the CoP within 0.5 mm."""
    from sole_fem.model import SoleModel

    H = SoleModel.default().thickness
    for foot in ("right", "left"):
        f, m = standing["g1"][foot], standing_modal["g1"][foot]
        assert m["force"][2] == pytest.approx(f["force"][2], rel=0.02), foot
        assert H - m["sole_pos"][2] == pytest.approx(H - f["sole_pos"][2], rel=0.02), foot
        assert np.all(np.abs(m["cop"][:2] - f["cop"][:2]) < 5e-4), foot
    fz = sum(standing_modal["g1"][k]["force"][2] for k in ("right", "left"))
    weight = (standing_modal["sim"].mass + standing_modal["m_soles"]) * GRAVITY
    assert fz == pytest.approx(weight, rel=0.02)


def test_ffrf_standing_carries_the_weight(standing):
    g, sim = standing["g1"], standing["sim"]
    fz = g["right"]["force"][2] + g["left"]["force"][2]
    weight = (sim.mass + standing["m_soles"]) * GRAVITY
    assert fz == pytest.approx(weight, rel=0.02)
    # the robot stands symmetrically: each foot carries half
    assert g["right"]["force"][2] == pytest.approx(0.5 * weight, rel=0.02)
    assert g["left"]["force"][2] == pytest.approx(0.5 * weight, rel=0.02)
    # friction carries no net horizontal load when standing still
    assert abs(g["right"]["force"][0] + g["left"]["force"][0]) < 0.01 * weight
    assert abs(g["right"]["force"][1] + g["left"]["force"][1]) < 0.01 * weight


def test_ground_truth_has_each_soles_modal_coordinates(standing_modal):
    """``ground_truth()[foot]["sole_modal"]`` is the sole's η now: with the sole's pose
    it gives the sole's deformed nodes (cosim.ffrf_sole.output.deformed_nodes), and
    the standing robot compresses each foam by a fraction of a mm."""
    from cosim.ffrf_sole import ep_rotation
    from cosim.ffrf_sole.output import deformed_nodes

    sim, g = standing_modal["sim"], standing_modal["g1"]
    for k, foot in enumerate(("right", "left")):
        sole = sim.ffrf_soles[k]
        q, _ = sole.coordinates(sim.mbs)
        eta = g[foot]["sole_modal"]
        assert eta.shape == (sole.modes.n_modes,) and np.array_equal(eta, q[7:])
        x, u = deformed_nodes(sole.modes, q[:3], ep_rotation(q[3:7]), eta)
        assert np.allclose(x, sole.deformed_nodes(sim.mbs), rtol=0, atol=1e-12)
        assert 1e-4 < u[sole.modes.bottom, 2].mean() < 1e-3, foot


def test_ffrf_standing_compression_matches_the_fem(standing):
    from sole_fem.model import SoleModel

    sm = SoleModel.default()
    fem = -float(sm.delta0[2])  # m, compression of the top-face centre under F_z0
    assert fem > 0
    for foot in ("right", "left"):
        g = standing["g1"][foot]
        # sole frame = top-face centre; the unloaded foam's bottom touches z = 0
        compression = sm.thickness - float(g["sole_pos"][2])
        # the FEM's delta0 is under F_z0 = 39 kg g / 2; scale to this foot's load
        expected = fem * float(g["force"][2]) / sm.fz0
        assert compression == pytest.approx(expected, rel=0.10), foot
        # the sole stays level: no roll (the CoP is on the sole's midline), and the pitch
        # the FEM's K6 gives for this foot's load at its CoP offset (measured: 0.785
        # against 0.762 mrad for a CoP 10 mm ahead of the sole's centre)
        dx = float(g["cop"][0] - g["sole_pos"][0])
        assert abs(g["cop"][1] - g["sole_pos"][1]) < 1e-3 and abs(dx) < 0.25 * sm.length
        fz = float(g["force"][2])
        pitch_fem = np.linalg.solve(np.asarray(sm.K6), [0, 0, fz, 0, fz * dx, 0])[4]
        R = np.asarray(g["sole_R"])
        assert abs(R[1, 2]) < 1e-4, foot  # roll < 0.1 mrad
        assert abs(float(np.arcsin(R[0, 2]))) == pytest.approx(abs(pitch_fem), rel=0.10), foot
        assert g["n_contacts"] > 0


def test_ffrf_standing_does_not_drift_or_penetrate(standing):
    for foot in ("right", "left"):
        d = standing["g1"][foot]["sole_pos"] - standing["g0"][foot]["sole_pos"]
        assert np.linalg.norm(d[:2]) < 1e-3, foot  # horizontal foot drift < 1 mm
        assert abs(d[2]) < 1e-4, foot
    # penalty contact: the deepest bottom node is within 0.2 mm of the surface
    assert standing["pen"] < 2e-4


def test_ffrf_force_sensors_see_the_contact(standing):
    s, g = standing["s1"], standing["g1"]
    # the ankle F/T sensors read the wrench the foot receives (sensor frame): the
    # vertical component carries the foot's load (no noise by default)
    for ft, foot in ((s.ft_right, "right"), (s.ft_left, "left")):
        R = g[foot]["sole_R"]  # sensor frame is aligned with the sole frame
        f_world = R @ np.asarray(ft)[0:3]
        assert f_world[2] == pytest.approx(g[foot]["force"][2], rel=1e-6)


# ------------------------------------------------------------------ walking
WALK_TIME = 3.2  # s of paper_flat: past the first weight transfer into single support


@pytest.fixture(scope="module")
def first_step():
    """paper_flat in closed loop, ffrf and bed, up to the first single support (the
    nonlinear "newton" contact scheme stalled at t = 2.26 s, when the right foot
    started to unload)."""
    from dataclasses import replace

    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    sc = replace(load_scenario("paper_flat"), max_time=WALK_TIME)
    return {sole: run_scenario(sc, sole=sole, progress=False, plots=False) for sole in ("ffrf", "modal", "bed")}


def test_ffrf_walks_through_the_first_weight_transfer(first_step):
    res = first_step["ffrf"]
    assert res.error == ""
    assert res.n_ticks == int(round(WALK_TIME / 0.005))
    log = res.log
    t = log["truth.t"]
    end = t > t[-1] - 0.2
    fr, fl = log["truth.right.force"], log["truth.left.force"]
    # the right foot lifts off (a last light touch of its heel or toe aside), the left
    # carries robot + soles
    weight = (39.0 + 2 * 0.02 * 0.224 * 0.13 * 200.0) * GRAVITY
    assert np.all(fr[end, 2] < 0.05 * weight)
    assert fr[-1, 2] == 0.0
    assert np.mean(fl[end, 2]) == pytest.approx(weight, rel=0.05)
    # the stance foot sticks: no friction chatter (sliding patches at ±μ F_z)
    assert np.max(np.linalg.norm(fl[end, :2], axis=1)) < 0.1 * weight
    assert res.metrics.com_rms_error_m < 0.02


def test_ffrf_and_bed_contact_agree_along_the_first_step(first_step):
    from cosim.sole_compare import compare_logs

    # CoP where both runs' foot carries > 100 N: a lightly loaded foot's CoP sits on
    # whichever heel or toe patches still touch and differs between the two models
    c = compare_logs(first_step["ffrf"].log, first_step["bed"].log, min_fz=100.0)
    for foot, d in c["feet"].items():
        # same controller, plan and seed: the feet's loads follow each other (measured
        # 6.7 N rms on each foot, 1.7 % of the weight)
        assert d["fz_rms_N"] < 15.0, foot
        assert d["cop_x_rms_m"] < 0.01 and d["cop_y_rms_m"] < 0.01, foot
        assert d["loaded_ticks"] > 300, foot


def test_modal_and_ffrf_contact_agree_along_the_first_step(first_step):
    """The same walk on the modal sole and on the exact FFRF body: each foot's F_z
    within 5 N rms over the first 3.2 s of paper_flat (the weight transfer into single
    support)."""
    from cosim.sole_compare import compare_logs

    assert first_step["modal"].error == ""
    c = compare_logs(first_step["modal"].log, first_step["ffrf"].log, min_fz=100.0)
    for foot, d in c["feet"].items():
        assert d["fz_rms_N"] < 5.0, foot
        assert d["cop_x_rms_m"] < 0.002 and d["cop_y_rms_m"] < 0.002, foot
    assert c["ticks"] == int(round(WALK_TIME / 0.005))


def test_ffrf_stands_on_gravel():
    """On the paper's gravel the soles rest on a few stones each: the load is carried
    and the foam conforms (the nonlinear contact scheme failed ~15 ms after the drop)."""
    from sole_fem.ground import GravelGround
    from walking_control.robot_model import half_sitting_joints

    sim = Simulation(sole="ffrf", terrain=GravelGround(seed=0), settle_time=0.5)
    try:
        qj = half_sitting_joints()
        sim.reset(qj)
        fz = []
        for _ in range(60):
            sim.advance(qj, 0.005)
            g = sim.ground_truth()
            fz.append(g["right"]["force"][2] + g["left"]["force"][2])
        weight = (sim.mass + sum(s.mass for s in sim.ffrf_soles)) * GRAVITY
        assert np.mean(fz[-20:]) == pytest.approx(weight, rel=0.02)
        n = [int(s.contact_state(sim.mbs).active.sum()) for s in sim.ffrf_soles]
        # on stones only part of the 84 patches touch
        assert all(0 < k < 84 for k in n), n
    finally:
        sim.close()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"sole": "ffrf", "ffrf_patches": (8, 0)}, "two integers >= 1"),
        ({"sole": "ffrf", "ffrf_patches": (2.5, 3)}, "two integers >= 1"),
        ({"sole": "bed", "ffrf_patches": (8, 5)}, "is for sole='ffrf'"),
    ],
)
def test_ffrf_patch_grid_is_validated(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Simulation(**kwargs)


def test_coarse_ffrf_patches_are_refused_on_gravel():
    from sole_fem.ground import GravelGround

    with pytest.raises(ValueError, match="28.0 mm pitch, coarser than 20 mm: allowed on flat ground only"):
        Simulation(sole="ffrf", terrain=GravelGround(seed=0), ffrf_patches=(8, 5))


def test_coarse_ffrf_patches_on_flat_ground():
    sim = Simulation(sole="ffrf", ffrf_patches=(8, 5), settle_time=0.0)
    cfg, modes = sim.ffrf
    assert cfg.patches == (8, 5) and modes.n_modes == 3 + 40 + 6


def test_unknown_sole_lists_ffrf():
    with pytest.raises(ValueError, match="allowed: bed, rigid, ffrf"):
        Simulation(sole="foam")


# ------------------------------------------------------- whole walks (modal vs bed)
@pytest.fixture(scope="module", params=["paper_flat", "paper_gravel"])
def whole_walk(request):
    from cosim.loop import run_scenario

    return request.param, {
        sole: run_scenario(request.param, sole=sole, progress=False, plots=False) for sole in ("modal", "bed")
    }


#: |COM RMS (modal) - COM RMS (bed)| allowed, m: the aim, 5 mm, on both terrains. With the
#: default controller (feet anchored where they land) the difference measures 0.3 mm on
#: flat ground and 1.2 mm on gravel (data/results/compare_soles_modal.md).
COM_RMS_TOLERANCE = {"paper_flat": 0.005, "paper_gravel": 0.005}


def test_modal_walks_like_the_bed_sole(whole_walk):
    """Closed loop, the whole walk: the modal sole walks (the run's success: plan
    completed, no fall, final COM within 5 cm) with a COM RMS error close to the bed
    sole's (COM_RMS_TOLERANCE)."""
    name, runs = whole_walk
    modal, bed = runs["modal"], runs["bed"]
    assert modal.error == "" and bed.error == ""
    assert modal.metrics.success, (name, modal.metrics.failure)
    assert bed.metrics.success, (name, bed.metrics.failure)
    d = abs(modal.metrics.com_rms_error_m - bed.metrics.com_rms_error_m)
    assert d < COM_RMS_TOLERANCE[name], (name, modal.metrics.com_rms_error_m, bed.metrics.com_rms_error_m)
