"""The flexible soles' deformed foam in the replay (cosim.replay_flexible): the log's
modal coordinates, the surface the page rebuilds from them against the ``--vtk-every``
files of the same ticks, and the deforming mesh in a real headless Chromium.

One short modal walk (``paper_flat`` to 3.2 s: from standing on both feet into the
first weight transfer, the right foot unloading) is run once with ``vtk_every=100``
(every 25th replay frame has its VTK files); the FFRF body gets a 0.2 s walk.
"""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest

from cosim.replay import build_replay, write_replay
from cosim.replay_browser import find_chromium
from cosim.replay_flexible import box_surface, run_modes

WALK_TIME = 3.2  # s of paper_flat: the right foot unloads from ~2.3 s on
VTK_EVERY = 100  # ticks: a multiple of the replay's stride (4 ticks)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    out = tmp_path_factory.mktemp("replay_modal")
    sc = replace(load_scenario("paper_flat"), max_time=WALK_TIME)
    res = run_scenario(sc, sole="modal", out_dir=out, progress=False, plots=False, vtk_every=VTK_EVERY)
    assert res.error == ""
    write_replay(out)  # from the folder: log.npz and summary.json only
    return out


@pytest.fixture(scope="module")
def scene(run_dir):
    html = (run_dir / "replay.html").read_text(encoding="utf-8")
    m = re.search(r'<script type="application/json" id="replay-scene">(.*?)</script>', html, re.S)
    return json.loads(m.group(1).replace("<\\/", "</"))


def _unpack(spec):
    import base64
    import gzip

    raw = gzip.decompress(base64.b64decode(spec["b64"]))
    return np.frombuffer(raw, dtype=np.dtype(spec["dtype"]).newbyteorder("<")).reshape(spec["shape"])


def _vtk(run_dir, foot, tick):
    import meshio

    return meshio.read(run_dir / "vtk" / f"{foot}_sole_{tick:06d}.vtu")


def _log(run_dir):
    from cosim.logs import read_npz

    return read_npz(run_dir / "log.npz")


# ----------------------------------------------------------------------------- no browser


def test_the_log_has_each_soles_modal_coordinates(run_dir):
    log = _log(run_dir)
    n = len(log["truth.t"])
    modes = run_modes(json.loads((run_dir / "summary.json").read_text()))
    for foot in ("right", "left"):
        eta = log[f"truth.{foot}.sole_modal"]
        assert eta.shape == (n, modes.n_modes)
        assert np.abs(eta).max() > 0  # the loaded foam deforms


def test_surface_is_the_vtk_files_deformed_shape(run_dir, scene):
    """At every tick with VTK files, the replay's surface (shape @ eta, float32 as the
    page gets it) is the files' displacement of those nodes to 1e-6 m (it is the same
    computation, cosim.ffrf_sole.output.deformed_nodes), and placed on the logged sole
    frame it is where the files put the nodes."""
    surf = scene["sole"]["surface"]
    ids = _unpack(surf["node_ids"])
    X = _unpack(surf["nodes"]).astype(float)
    shape = _unpack(surf["shape"]).astype(float)
    eta = _unpack(surf["eta"]).astype(float)
    ticks = list(_unpack(scene["ticks"]))
    pos, quat = _unpack(scene["pos"]).astype(float), _unpack(scene["quat"]).astype(float)
    names = scene["frames_names"]
    from cosim.replay_geometry import rot_from_quat

    checked, u_max = 0, 0.0
    for tick in range(0, ticks[-1] + 1, VTK_EVERY):
        i = ticks.index(tick)
        for f, (foot, frame) in enumerate((("right", "r_sole"), ("left", "l_sole"))):
            mesh = _vtk(run_dir, foot, tick)
            u_vtk = mesh.point_data["displacement_sole_frame"][ids]
            u = shape @ eta[i, f]
            assert np.abs(u - u_vtk).max() < 1e-6, (tick, foot)
            j = names.index(frame)
            x = pos[i, j] + (X + u) @ rot_from_quat(*quat[i, j]).T
            assert np.abs(x - mesh.points[ids]).max() < 1e-5, (tick, foot)
            u_max = max(u_max, float(np.abs(u_vtk).max()))
            checked += 1
    assert checked >= 10
    assert u_max > 1e-4  # the soles carry the robot: a real deformation was compared


def test_the_ffrf_sole_is_drawn_deformed_too(tmp_path):
    """The exact FFRF body (a 0.2 s walk: it runs at RTF ~0.15): its replay surface is
    its VTK files' displacement as well."""
    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    sc = replace(load_scenario("paper_flat"), max_time=0.2)
    run_scenario(sc, sole="ffrf", out_dir=tmp_path, progress=False, plots=False, vtk_every=20)
    scene = build_replay(tmp_path)
    surf = scene["sole"]["surface"]
    ids, shape = _unpack(surf["node_ids"]), _unpack(surf["shape"]).astype(float)
    eta = _unpack(surf["eta"]).astype(float)
    ticks = list(_unpack(scene["ticks"]))
    for tick in (0, 20):
        for f, foot in enumerate(("right", "left")):
            u_vtk = _vtk(tmp_path, foot, tick).point_data["displacement_sole_frame"][ids]
            assert np.abs(u_vtk).max() > 1e-4
            assert np.abs(shape @ eta[ticks.index(tick), f] - u_vtk).max() < 1e-6, (tick, foot)


def test_bottom_is_coloured_by_the_foams_compression(run_dir, scene):
    log = _log(run_dir)
    sole = scene["sole"]
    assert sole["kind"] == "modal" and "deformed foam" in sole["note"]
    ticks = _unpack(scene["ticks"])
    comp = _unpack(sole["compression"])  # (F, 2 feet, nb) uint8
    nb = sole["surface"]["n_bottom"]
    assert comp.shape == (len(ticks), 2, nb) and _unpack(sole["points"]).shape == (nb, 3)
    fz = log["truth.right.force"][ticks, 2]
    loaded, unloaded = int(np.argmax(fz)), int(np.argmin(fz))
    assert fz[unloaded] == 0.0 and fz[loaded] > 150.0
    # measured: mean 108 / 255 under half the weight, 0 unloaded
    assert comp[loaded, 0].mean() > 60
    assert comp[unloaded, 0].mean() < 5  # the unloaded right sole has sprung back
    # the foam's static compression under up to the weight: a fraction of a mm
    assert 1e-4 < sole["compression_scale_m"] <= sole["compression_max_m"] < 3e-3


def test_surface_triangles_close_the_foam_box_outwards():
    """The surface of the FEM box mesh: the bottom face and the five others cover the
    box's faces once, wound outwards (the enclosed signed volume is the box's)."""
    from cosim.ffrf_sole import FFRFSoleConfig, build_modes

    cfg = FFRFSoleConfig()
    modes = build_modes(cfg)
    nodes, bot, other = box_surface(modes.nodes, modes.bottom)
    assert np.array_equal(nodes[: len(modes.bottom)], modes.bottom)
    assert len(set(nodes.tolist())) == len(nodes)
    V = modes.nodes[nodes]

    def areas_volume(tris):
        a, b, c = V[tris[:, 0]], V[tris[:, 1]], V[tris[:, 2]]
        n = np.cross(b - a, c - a)
        return 0.5 * np.linalg.norm(n, axis=1).sum(), np.einsum("ij,ij->", a, n) / 6.0, n

    L, W, H = cfg.length, cfg.width, cfg.thickness
    a_bot, _, n_bot = areas_volume(bot)
    assert a_bot == pytest.approx(L * W, rel=1e-9)
    assert np.all(n_bot[:, 2] < 0)  # the bottom faces down
    a_all, vol, _ = areas_volume(np.vstack([bot, other]))
    assert a_all == pytest.approx(2 * (L * W + L * H + W * H), rel=1e-9)
    assert vol == pytest.approx(L * W * H, rel=1e-9)
    with pytest.raises(ValueError, match="structured box mesh"):
        box_surface(modes.nodes[:-1], modes.bottom)


def test_a_modal_count_that_does_not_match_is_refused(run_dir, tmp_path):
    import shutil

    from cosim.logs import write_npz

    log = _log(run_dir)
    for foot in ("right", "left"):
        log[f"truth.{foot}.sole_modal"] = log[f"truth.{foot}.sole_modal"][:, :-1]
    write_npz(tmp_path / "log.npz", log)
    shutil.copy(run_dir / "summary.json", tmp_path / "summary.json")
    with pytest.raises(ValueError, match=r"the log has \d+ modal coordinates per sole; the rebuilt mode basis has"):
        build_replay(tmp_path)


# ----------------------------------------------------------------------------- in Chromium

needs_browser = pytest.mark.skipif(find_chromium() is None, reason="no Chromium found (apt-get install chromium)")


@needs_browser
def test_page_deforms_the_sole_mesh(run_dir, scene):
    """In Chromium: the right sole's surface vertices differ between the frame where the
    right foot carries the most and the one where it is unloaded, and at a VTK tick they
    are the files' deformed nodes (sole frame); no console error."""
    pytest.importorskip("playwright", reason="the playwright package is not installed")
    from cosim.replay_browser import open_replay

    log = _log(run_dir)
    ticks = list(_unpack(scene["ticks"]))
    fz = log["truth.right.force"][ticks, 2]
    loaded, unloaded = int(np.argmax(fz)), int(np.argmin(fz))
    ids = _unpack(scene["sole"]["surface"]["node_ids"])
    X = _unpack(scene["sole"]["surface"]["nodes"]).astype(float)
    times = list(_unpack(scene["t"]))
    read = "Array.from(replay.scene.getObjectByName('r_sole:surface').geometry.attributes.position.array)"
    with open_replay(run_dir / "replay.html", width=900, height=600) as pg:
        assert pg.evaluate("replay.scene.getObjectByName('r_sole:points')") is None  # no undeformed points

        def vertices(i):
            pg.evaluate(f"replay.setTime({float(times[i])!r})")
            return np.array(pg.evaluate(read)).reshape(-1, 3)

        v_loaded, v_unloaded = vertices(loaded), vertices(unloaded)
        dz = np.abs(v_loaded[:, 2] - v_unloaded[:, 2]).max()
        assert dz > 1e-4, dz  # the loaded foam is compressed by a fraction of a mm
        tick = VTK_EVERY * (ticks[loaded] // VTK_EVERY)
        u_page = vertices(ticks.index(tick)) - X
        u_vtk = _vtk(run_dir, "right", tick).point_data["displacement_sole_frame"][ids]
        assert np.abs(u_page - u_vtk).max() < 1e-6
        pg.evaluate("replay.play()")
        pg.wait_for_function("replay.time > 0.2", timeout=10_000)
        pg.evaluate("replay.pause()")
        assert pg.replay_errors == [] and pg.replay_requests == []
