"""The 3-D replay (cosim.replay): what it packs, and what a real headless Chromium shows.

One short walk (``paper_flat`` through the middle of the first single support,
3.6 s) is run once; its ``replay.html`` is written by the loop's own outputs hook.
Browser tests open it through Playwright in Debian's Chromium (skipped, with the
reason, when Chromium or playwright is missing; ``.ci/run`` installs Chromium).
"""

from __future__ import annotations

import json
import re
import threading
import urllib.request
from dataclasses import replace

import numpy as np
import pytest

from cosim.replay import REPLAY_HZ, build_replay, load_run, write_replay
from cosim.replay_browser import find_chromium

WALK_TIME = 3.6  # s: the first single support (right foot swinging) runs 3.0 ... 4.0 s


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    out = tmp_path_factory.mktemp("replay_walk")
    sc = replace(load_scenario("paper_flat"), max_time=WALK_TIME)
    run_scenario(sc, out_dir=out, progress=False)
    return out


@pytest.fixture(scope="module")
def log(run_dir):
    return load_run(run_dir)[0]


def _scene_of(html: str) -> dict:
    m = re.search(r'<script type="application/json" id="replay-scene">(.*?)</script>', html, re.S)
    return json.loads(m.group(1).replace("<\\/", "</"))


def _unpack(spec):
    import base64
    import gzip

    raw = gzip.decompress(base64.b64decode(spec["b64"]))
    return np.frombuffer(raw, dtype=np.dtype(spec["dtype"]).newbyteorder("<")).reshape(spec["shape"])


def _mid_swing(log):
    """(time, swing foot) at the middle of the first single support in the log."""
    ssp = np.flatnonzero(np.asarray(log["ctrl.phase"]).astype(str) == "ssp")
    assert len(ssp), "the short walk must reach single support"
    run = ssp[: np.argmax(np.diff(ssp) > 1) + 1] if np.any(np.diff(ssp) > 1) else ssp
    k = int(run[len(run) // 2]) if run[-1] < len(log["truth.t"]) - 1 else int(run[0] + 100)
    stance = str(log["ctrl.stance"][k])
    return k, ("right" if stance == "left" else "left")


# ----------------------------------------------------------------------------- no browser


def test_walk_writes_a_self_contained_replay(run_dir, log):
    path = run_dir / "replay.html"
    assert path.is_file()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert str(path) in summary["files"]
    html = path.read_text(encoding="utf-8")
    # no network at open time: no http(s) URL is loaded by the page (only text mentions)
    assert not re.search(r"""(src|href)\s*=\s*["']?https?:""", html)
    assert "import(" in html and "DecompressionStream" in html
    scene = _scene_of(html)
    t = _unpack(scene["t"])
    assert np.all(np.diff(t) >= 1.0 / REPLAY_HZ - 1e-6)  # at most 50 frames per second
    assert t[0] == 0.0 and t[-1] <= log["truth.t"][-1]
    assert len(t) == len(range(0, len(log["truth.t"]), 4))


def test_links_are_posed_from_the_logged_configuration(run_dir, log):
    """Forward kinematics of (pelvis pose, 34 joints) from the log reproduces the
    simulator's own logged sole frames and pelvis: the configuration is complete."""
    scene = build_replay(run_dir)
    ticks = _unpack(scene["ticks"])
    names = scene["frames_names"]
    pos = _unpack(scene["pos"]).astype(float)
    for foot, frame in (("right", "r_sole"), ("left", "l_sole")):
        err = np.abs(pos[:, names.index(frame)] - log[f"truth.{foot}.sole_pos"][ticks]).max()
        assert err < 1e-6, (foot, err)
    assert np.abs(pos[:, names.index("pelvis")] - log["truth.pelvis_pos"][ticks]).max() < 1e-6
    assert {b["name"] for b in scene["bodies"]} >= {"pelvis", "torso", "head", "r_foot", "l_foot"}


def test_sole_compression_and_contact_markers(run_dir, log):
    scene = build_replay(run_dir)
    ticks = list(_unpack(scene["ticks"]))
    k, swing = _mid_swing(log)
    i = ticks.index(k - k % 4)
    comp = _unpack(scene["sole"]["compression"])  # (F, 2 feet, N) uint8
    f_sw, f_st = (0, 1) if swing == "right" else (1, 0)
    assert comp[i, f_sw].max() == 0  # the swing foot's sole touches nothing
    assert comp[i, f_st].mean() > 40  # the stance foot's sole carries the robot
    c_scale, c_max = scene["sole"]["compression_scale_m"], scene["sole"]["compression_max_m"]
    # the bed sole's static compression under the full weight is ~0.3-0.6 mm per point
    assert 2e-4 < c_scale <= c_max < 3e-3
    force = _unpack(scene["markers"]["force"])
    assert np.allclose(force[:, 0], log["truth.right.force"][ticks], atol=1e-3)
    n = _unpack(scene["markers"]["support_count"])
    assert n[0] >= 4 and n[i] == 4  # both footprints, then the stance footprint (a rectangle)
    assert scene["terrain"]["kind"] == "flat" and scene["fall"] is None
    assert "surface" not in scene["sole"]  # the bed sole: points, no deforming mesh


def test_terrain_has_every_stone(run_dir):
    from cosim.scenario import load_scenario

    ground = load_scenario("plank_to_gravel").build_terrain()
    scene = build_replay(run_dir, terrain=ground)
    ter = scene["terrain"]
    assert ter["kind"] == "plank_to_gravel"
    assert ter["gravel"]["n_stones"] == ground.gravel.n_stones > 100
    assert np.allclose(_unpack(ter["gravel"]["centers"]), ground.gravel.centers, atol=1e-6)
    assert ter["plank"]["x_end"] == pytest.approx(ground.x_end)


def test_a_flexible_sole_run_shows_the_undeformed_foam(tmp_path, run_dir):
    import shutil

    for sole in ("modal", "ffrf", "jelly"):
        d = tmp_path / sole
        d.mkdir()
        shutil.copy(run_dir / "log.npz", d / "log.npz")
        summary = json.loads((run_dir / "summary.json").read_text())
        (d / "summary.json").write_text(json.dumps({**summary, "sole": sole}))
        if sole == "jelly":
            with pytest.raises(ValueError, match=r"summary sole 'jelly' is unknown; allowed: bed, rigid, ffrf, modal"):
                build_replay(d)
            continue
        scene = build_replay(d)
        assert scene["sole"]["kind"] == sole
        assert "deformed surface is not logged" in scene["sole"]["note"]
        assert _unpack(scene["sole"]["points"]).shape == (84, 3)  # the 12 x 7 foam bottom


def test_bad_inputs_are_one_line_errors(tmp_path, run_dir):
    with pytest.raises(ValueError, match="does not exist"):
        write_replay(tmp_path / "nope")
    with pytest.raises(ValueError, match="has no log.npz"):
        write_replay(tmp_path)
    with pytest.raises(ValueError, match=r"hz 60 is invalid; allowed: a rate in \(0, 50\]"):
        build_replay(run_dir, hz=60)
    with pytest.raises(ValueError, match="source must be a run folder or a RunResult"):
        build_replay(42)


def test_cli_prints_the_path_and_serves_it(run_dir, capsys):
    from cosim.cli import main
    from cosim.replay_cli import make_server

    assert main(["replay", str(run_dir), "--no-open"]) == 0
    assert capsys.readouterr().out.strip() == str((run_dir / "replay.html").resolve())
    srv = make_server(run_dir, port=0)
    th = threading.Thread(target=srv.serve_forever, daemon=True)
    th.start()
    try:
        url = f"http://127.0.0.1:{srv.server_address[1]}/replay.html"
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.read() == (run_dir / "replay.html").read_bytes()
    finally:
        srv.shutdown()
        srv.server_close()
    with pytest.raises(ValueError, match="port 70000 is invalid"):
        make_server(run_dir, port=70000)


# ----------------------------------------------------------------------------- in Chromium

needs_browser = pytest.mark.skipif(find_chromium() is None, reason="no Chromium found (apt-get install chromium)")


@pytest.fixture
def page(run_dir):  # one browser per test: two Playwright sessions cannot overlap
    pytest.importorskip("playwright", reason="the playwright package is not installed")
    from cosim.replay_browser import open_replay

    with open_replay(run_dir / "replay.html", width=1000, height=700) as pg:
        yield pg


@needs_browser
def test_page_loads_offline_without_errors(page):
    """The context is offline and every non-local request is aborted and recorded:
    the page still builds its scene (three.js inlined), with no console error."""
    assert page.evaluate("replay.ready") is True
    assert page.evaluate("document.getElementById('error').style.display") != "block"
    n_meshes = page.evaluate("(() => { let n = 0; replay.scene.traverse(o => { if (o.isMesh) n++; }); return n; })()")
    assert n_meshes > 40  # 35 links + soles + markers + ground
    page.evaluate("replay.setTime(replay.duration / 2)")
    page.evaluate("replay.play()")
    # playing moves the time on (polled up to 10 s: a loaded machine renders slowly)
    page.wait_for_function("replay.time > replay.duration / 2", timeout=10_000)
    page.evaluate("replay.pause()")
    assert page.replay_requests == []
    assert page.replay_errors == []


@needs_browser
def test_pelvis_in_the_scene_graph_is_where_the_log_says(page, log):
    frames = page.evaluate("replay.frameTimes")
    ticks = page.evaluate("replay.ticks")
    for i in (0, len(frames) // 2, len(frames) - 1):
        page.evaluate(f"replay.setTime({frames[i]!r})")
        p = np.array(page.evaluate("replay.worldPosition('pelvis')"))
        assert np.abs(p - log["truth.pelvis_pos"][ticks[i]]).max() < 1e-5, (frames[i], p)
    # between frames the page interpolates: within 0.5 mm of the logged tick
    k = ticks[len(ticks) // 2] + 2
    page.evaluate(f"replay.setTime({float(log['truth.t'][k])!r})")
    p = np.array(page.evaluate("replay.worldPosition('pelvis')"))
    assert np.abs(p - log["truth.pelvis_pos"][k]).max() < 5e-4
    assert page.replay_errors == []


def _shot(page, t):
    from io import BytesIO

    from PIL import Image

    page.evaluate(f"replay.setView('front', 3.0); replay.setTime({t!r})")
    img = np.asarray(Image.open(BytesIO(page.screenshot())).convert("RGB")).astype(int)
    names = page.evaluate("replay.bodyNames.concat(['r_sole', 'l_sole'])")
    marks = ["com", "com_ref", "zmp_meas", "zmp_ref", "cop_right", "cop_left", "force_right", "force_left", "support"]
    rects = page.evaluate("(n) => Object.fromEntries(n.map(x => [x, replay.screenRect(x)]))", names + marks)
    return img, rects, names, marks


def _mask(shape, rects, pad=3):
    m = np.zeros(shape, bool)
    for r in rects:
        x0, y0 = int(np.floor(r["x0"] - pad)), int(np.floor(r["y0"] - pad))
        x1, y1 = int(np.ceil(r["x1"] + pad)), int(np.ceil(r["y1"] + pad))
        m[max(0, y0) : max(0, y1), max(0, x0) : max(0, x1)] = True
    return m


@needs_browser
def test_mid_swing_differs_from_t0_where_the_swing_leg_is(page, log):
    """Front view, screenshots at t = 0 and mid-swing. The upper body moves too (the
    COM shifts ~8 cm over the stance foot in double support), so the regions are:
    the static world (everything outside the links' and markers' screen boxes) must
    not change; the swing foot must; in the band of the feet the changes must lie in
    the swing leg's boxes; the stance foot must stay."""
    k, swing = _mid_swing(log)
    sw, st = swing[0], ("l" if swing == "right" else "r")
    t_mid = float(log["truth.t"][k])
    img0, r0, names, marks = _shot(page, 0.0)
    img1, r1, _, _ = _shot(page, t_mid)
    img0b, _, _, _ = _shot(page, 0.0)
    assert np.array_equal(img0, img0b)  # the same time draws the same picture
    shape = img0.shape[:2]
    hud = page.evaluate(
        "['info', 'legend', 'controls', 'soles'].map(i => { const r = document."
        "getElementById(i).getBoundingClientRect(); return {x0: r.left, "
        "y0: r.top, x1: r.right, y1: r.bottom}; })"
    )
    changed = (np.abs(img0 - img1).max(axis=2) > 30) & ~_mask(shape, hud, pad=1)
    robot = _mask(shape, [r[n] for r in (r0, r1) for n in names + marks], pad=6)
    markers = _mask(shape, [r[n] for r in (r0, r1) for n in marks])
    swing_leg = _mask(
        shape, [r[f"{sw}_{n}"] for r in (r0, r1) for n in ("thigh", "shank", "ankle_pitch_link", "foot", "sole")]
    )
    # the robot is on screen and the swing leg moved a lot
    assert robot.mean() > 0.03
    swing_foot = _mask(shape, [r1[f"{sw}_foot"], r1[f"{sw}_sole"]], pad=0)
    assert changed[swing_foot].mean() > 0.3
    # nothing else in the world changed
    assert changed[~robot].mean() < 1e-3
    # in the rows of the feet, changes are in the swing leg's boxes
    feet = [r[f"{s}_{n}"] for r in (r0, r1) for s in "rl" for n in ("foot", "sole")]
    band = np.zeros(shape, bool)
    band[int(min(r["y0"] for r in feet)) - 3 : int(max(r["y1"] for r in feet)) + 3, :] = True
    in_band = changed & band & ~markers
    assert in_band.sum() > 200
    assert (in_band & swing_leg).sum() / in_band.sum() > 0.8
    # the stance foot stays
    stance_foot = _mask(shape, [r0[f"{st}_foot"], r0[f"{st}_sole"]], pad=0) & ~swing_leg & ~markers
    assert stance_foot.sum() > 200
    assert changed[stance_foot].mean() < 0.1
    assert page.replay_errors == []


def test_a_fall_is_shown_where_and_when_it_happened(tmp_path):
    """Rigid mode on gravel falls (the paper's outcome): the replay's fall marker is
    at the first tick whose pelvis is below the fall height, and the page offers it."""
    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    sc = replace(load_scenario("paper_gravel"), max_time=7.0)
    res = run_scenario(sc, mode="rigid", out_dir=tmp_path, progress=False, plots=False)
    write_replay(tmp_path)  # from the folder: terrain rebuilt from the scenario's name
    assert res.metrics.fell, "this walk is expected to fall (README: rigid on gravel falls at 4.7 s)"
    scene = build_replay(tmp_path)
    z = res.log["truth.pelvis_pos"][:, 2]
    k = int(np.flatnonzero(z < sc.fall_height)[0])
    assert scene["fall"]["tick"] == k
    assert scene["fall"]["t"] == pytest.approx(res.log["truth.t"][k])
    assert scene["fall"]["xy"] == pytest.approx(list(res.log["truth.pelvis_pos"][k, :2]))
    assert scene["verdict"]["kind"] == "fall"
    assert scene["verdict"]["text"] == f"falls at {res.log['truth.t'][k]:.2f} s"
    if find_chromium() is None:
        pytest.skip("no Chromium found (apt-get install chromium): page part not run")
    pytest.importorskip("playwright", reason="the playwright package is not installed")
    from cosim.replay_browser import open_replay

    with open_replay(tmp_path / "replay.html", width=900, height=600) as pg:
        assert pg.evaluate("document.getElementById('verdict').textContent") == scene["verdict"]["text"]
        pg.click("#goto-fall")
        assert pg.evaluate("replay.time") == pytest.approx(scene["fall"]["t"])
        assert pg.evaluate("replay.worldPosition('fall')")[:2] == pytest.approx(scene["fall"]["xy"], abs=1e-6)
        assert pg.replay_errors == [] and pg.replay_requests == []
