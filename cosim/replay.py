"""The 3-D replay of a run: one self-contained ``replay.html`` that a browser opens offline.

``write_replay(source, path=None)`` builds it from a finished run folder (its
``log.npz`` and ``summary.json``) or from a ``cosim.loop.RunResult``;
``build_replay(source)`` returns the scene (a JSON-ready dict) without writing.

What the page shows (``cosim/replay_assets/replay.js`` draws it with three.js):

- the robot's links as the boxes of the robot table (the URDF's visual boxes,
  ``walking_control.robot_model``), placed by Pinocchio's forward kinematics of
  the *logged ground-truth configuration* (``truth.pelvis_pos``, ``truth.pelvis_R``
  — the free flyer's frame is the pelvis — and the 34 ``truth.q``) with the same
  model the simulation ran;
- the terrain: the ground plane, the plank, and every stone of the gravel bed as the
  ellipsoid ``sole_fem.ground.GravelGround`` defines (centre, semi-axes, yaw);
- each sole: its foam block and contact points (``cosim.soles``: 12 x 7 for the bed
  sole, 13 x 8 for the rigid foot) coloured by compression. For ``bed`` / ``rigid``
  the compression is the contact model's own penetration ``d = (h - p_z) n_z`` of
  each point against the terrain, computed from the logged sole pose. The FFRF
  sole's deformed surface is not in the log (only ``--vtk-every`` writes it): for
  ``ffrf`` the points are the 12 x 7 grid of the foam bottom and the colour is the
  *undeformed* sole's interference with the terrain, and the page says so;
- per foot the true contact force as an arrow at its CoP (1 mm per N), the true
  COM and the controller's COM reference, the measured ZMP (the controller's, from
  the F/T sensors) and its reference, the support polygon (convex hull of the
  footprints of the feet in contact), the COM paths;
- a time slider, play / pause, playback speed, camera views, the verdict and
  metrics of ``summary.json``, and where and when the robot fell.

Sampling: ``hz`` frames per second (default and maximum 50: every 4th tick of the
200 Hz log); the page interpolates between frames (positions linearly, rotations
by slerp), so at a frame time it shows the logged state exactly (to float32).
Arrays are float32 (uint8 for compressions), gzip-compressed and base64-encoded;
three.js (vendored from npm, ``cosim/replay_assets/three/SOURCE.md``) is inlined the
same way and unpacked by the browser's ``DecompressionStream``.

Public API: ``build_replay``, ``write_replay``, ``replay_html``, ``load_run``,
``REPLAY_HZ``, ``THREE_VERSION``.
"""
from __future__ import annotations

import base64
import gzip
import json
import math
from pathlib import Path

import numpy as np

from sole_fem.atomic import write_text
from sole_fem.gait import SIDES

REPLAY_HZ = 50.0  # frames per second, and the most allowed
THREE_VERSION = "0.187.0"
ASSETS = Path(__file__).resolve().parent / "replay_assets"
THREE_FILES = {"core": "three.core.js", "module": "three.module.js", "orbit": "OrbitControls.js"}
FEET = SIDES  # sole_fem.gait: the one list of sides
SOLE_FRAMES = ("r_sole", "l_sole")
FORCE_SCALE = 0.001  # m of arrow per N
REQUIRED = ("truth.t", "truth.pelvis_pos", "truth.pelvis_R", "truth.q", "truth.com",
            "truth.right.force", "truth.right.cop", "truth.right.n_contacts",
            "truth.left.force", "truth.left.cop", "truth.left.n_contacts")
METRIC_ROWS = (  # (summary key, label, scale, unit)
    ("com_rms_error_m", "COM RMS error", 100.0, "cm"),
    ("zmp_rms_error_m", "ZMP RMS error", 100.0, "cm"),
    ("final_com_error_m", "final COM error", 100.0, "cm"),
    ("min_zmp_margin_m", "min ZMP margin", 100.0, "cm"),
    ("min_pelvis_height_m", "min pelvis height", 1.0, "m"),
    ("sim_time_s", "simulated", 1.0, "s"),
    ("rtf", "real-time factor", 1.0, ""),
)


# ----------------------------------------------------------------------------- inputs


def load_run(run_dir) -> tuple[dict, dict]:
    """``(log, summary)`` of a finished run folder (``log.npz``, ``summary.json``)."""
    from cosim.logs import read_npz

    d = Path(run_dir)
    if not d.is_dir():
        raise ValueError(f"run folder {str(d)!r} does not exist (expected a folder written by "
                         "softsole walk --out DIR)")
    for name in ("log.npz", "summary.json"):
        if not (d / name).is_file():
            raise ValueError(f"run folder {str(d)!r} has no {name} (a finished run writes "
                             "log.npz and summary.json)")
    try:
        summary = json.loads((d / "summary.json").read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{d / 'summary.json'} is not valid JSON: {exc}") from None
    return read_npz(d / "log.npz"), summary


def _source(source) -> tuple[dict, dict]:
    if hasattr(source, "log") and hasattr(source, "summary"):  # a RunResult
        return dict(source.log), source.summary()
    if isinstance(source, (str, Path)):
        return load_run(source)
    raise ValueError(f"source must be a run folder or a RunResult, got {type(source).__name__}")


def _scenario(summary: dict):
    from cosim.scenario import load_scenario

    name = summary.get("scenario")
    try:
        return load_scenario(name) if name else None
    except (ValueError, OSError):
        return None


def _resolve_terrain(summary: dict, terrain):
    if terrain is not None:
        return terrain
    sc = _scenario(summary)
    if sc is None:
        raise ValueError(f"terrain: the run's scenario {summary.get('scenario')!r} cannot be "
                         "loaded to rebuild its terrain; pass terrain= (a sole_fem.ground object)")
    return sc.build_terrain()


# ----------------------------------------------------------------------------- packing


def _pack(a, dtype="f4") -> dict:
    """An array as {dtype, shape, b64}: little-endian bytes, gzip, base64."""
    arr = np.ascontiguousarray(np.asarray(a), dtype=np.dtype(dtype).newbyteorder("<"))
    raw = gzip.compress(arr.tobytes(), compresslevel=6, mtime=0)
    return {"dtype": dtype, "shape": list(arr.shape), "b64": base64.b64encode(raw).decode("ascii")}


def _pack_text(text: str) -> str:
    return base64.b64encode(gzip.compress(text.encode("utf-8"), compresslevel=9, mtime=0)).decode()


def _num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


# ----------------------------------------------------------------------------- scene parts


def _frames(log: dict, summary: dict, hz: float) -> np.ndarray:
    if isinstance(hz, bool) or not isinstance(hz, (int, float)) or not (0 < hz <= REPLAY_HZ):
        raise ValueError(f"hz {hz!r} is invalid; allowed: a rate in (0, {REPLAY_HZ:g}] frames/s")
    t = np.asarray(log["truth.t"], float)
    dt = _num(summary.get("control_period_s"))
    if dt is None or dt <= 0:
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / hz
    stride = max(1, int(math.ceil(1.0 / (hz * dt) - 1e-9)))
    return np.arange(0, len(t), stride)


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return np.asarray(pin.Quaternion(np.asarray(R, float)).coeffs())  # x, y, z, w


def body_poses(log: dict, idx: np.ndarray, table=None):
    """World poses of every body frame and both sole frames at the ticks ``idx``, by
    Pinocchio's forward kinematics of the logged configuration. Returns
    ``(names, pos (F, B, 3), quat (F, B, 4) as x, y, z, w, table)``."""
    import pinocchio as pin

    from walking_control.robot_model import build_pinocchio_model, load_robot_table

    table = table or load_robot_table()
    model = build_pinocchio_model(table)
    data = model.createData()
    names = [b.name for b in table.bodies] + list(SOLE_FRAMES)
    fids = [model.getFrameId(n) for n in names]
    pp = np.asarray(log["truth.pelvis_pos"], float)
    pR = np.asarray(log["truth.pelvis_R"], float)
    qj = np.asarray(log["truth.q"], float)
    if qj.shape[1] != model.nq - 7:
        raise ValueError(f"truth.q has {qj.shape[1]} joints; the robot model has {model.nq - 7}")
    pos = np.empty((len(idx), len(names), 3))
    quat = np.empty((len(idx), len(names), 4))
    q = np.zeros(model.nq)
    for i, k in enumerate(idx):
        q[0:3] = pp[k]
        q[3:7] = _quat_xyzw(pR[k])
        q[7:] = qj[k]
        pin.framesForwardKinematics(model, data, q)
        for j, f in enumerate(fids):
            M = data.oMf[f]
            pos[i, j] = M.translation
            quat[i, j] = _quat_xyzw(M.rotation)
    return names, pos, quat, table


def _side(name: str) -> str:
    return "right" if name.startswith("r_") else "left" if name.startswith("l_") else "centre"


def _sole_points(kind: str, sole_model):
    from cosim.soles import build_sole

    if kind == "rigid":
        return build_sole("rigid"), "penetration of the rigid foot's contact points"
    if kind == "ffrf":
        return (build_sole("bed", sole_model=sole_model),
                "interference of the undeformed foam with the terrain (the FFRF sole's "
                "deformed surface is not logged)")
    return build_sole("bed", sole_model=sole_model), "compression of the bed sole's points"


def _compression(ground, sole, R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(F, N) penetration d = (h - p_z) n_z >= 0 of the sole points (cosim.soles' law)."""
    pts = p[:, None, :] + np.einsum("fij,nj->fni", R, sole.p_normal)
    d = np.zeros(pts.shape[:-1])
    near = pts[..., 2] < _terrain_top(ground)  # points above the highest terrain touch nothing
    if near.any():
        x, y, z = pts[..., 0][near], pts[..., 1][near], pts[..., 2][near]
        dn = np.maximum(0.0, ground.height(x, y) - z)
        hit = dn > 0  # the normal only where a point touches (its gradient costs 4 heights)
        if hit.any():
            dn[hit] *= ground.normal(x[hit], y[hit])[..., 2]
        d[near] = dn
    return d


def _terrain_top(ground) -> float:
    """An upper bound of the terrain height (m)."""
    from sole_fem.ground import FlatGround, GravelGround, PlankToGravel

    if isinstance(ground, FlatGround):
        return float(ground.z)
    if isinstance(ground, GravelGround):
        return float(ground.z)
    if isinstance(ground, PlankToGravel):
        return max(float(ground.plank_top), float(ground.gravel.z))
    return np.inf


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise) of 2-D points by the monotone chain."""
    pts = sorted(set(map(tuple, np.round(points, 9))))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for pt in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], pt) <= 0:
            lower.pop()
        lower.append(pt)
    for pt in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], pt) <= 0:
            upper.pop()
        upper.append(pt)
    return np.array(lower[:-1] + upper[:-1])


def _support(log: dict, idx: np.ndarray, R: np.ndarray, p: np.ndarray, sole):
    """Per frame: number of hull vertices and the hull (F, 8, 3) of the footprints of
    the feet in contact (``truth.<foot>.n_contacts > 0``), at the contact surface."""
    L, W, H = sole.length, sole.width, sole.thickness
    corners = np.array([[sx * L / 2, sy * W / 2, -H] for sx in (-1, 1) for sy in (-1, 1)])
    count = np.zeros(len(idx), np.uint8)
    out = np.zeros((len(idx), 8, 3))  # unused slots repeat the first vertex (no NaN)
    for i, k in enumerate(idx):
        cw = [p[i, f] + corners @ R[i, f].T for f, foot in enumerate(FEET)
              if log[f"truth.{foot}.n_contacts"][k] > 0]
        if not cw:
            continue
        c = np.vstack(cw)
        hull = _hull(c[:, :2])
        z = float(c[:, 2].mean()) + 0.001
        count[i] = len(hull)
        out[i, :, :2] = hull[0]
        out[i, :len(hull), :2] = hull
        out[i, :, 2] = z
    return count, out


def _terrain_scene(ground, xy_range) -> dict:
    from sole_fem.ground import FlatGround, GravelGround, PlankToGravel

    (x0, x1), (y0, y1) = xy_range
    area = [x0 - 0.8, x1 + 0.8, y0 - 0.6, y1 + 0.6]

    def gravel(g: GravelGround) -> dict:
        return {"bed_z": float(g.bed_z), "extent": [float(v) for v in g.extent],
                "n_stones": g.n_stones, "centers": _pack(g.centers), "semi_axes": _pack(g.semi_axes),
                "yaw": _pack(g.yaw)}

    if isinstance(ground, FlatGround):
        return {"kind": "flat", "z": float(ground.z), "area": area}
    if isinstance(ground, GravelGround):
        return {"kind": "gravel", "z": float(ground.bed_z), "area": area, "gravel": gravel(ground)}
    if isinstance(ground, PlankToGravel):
        ex = ground.extent
        return {"kind": "plank_to_gravel", "z": float(ground.gravel.bed_z), "area": area,
                "plank": {"x_start": float(ex[0]), "x_end": float(ground.x_end),
                          "top": float(ground.plank_top), "y": [float(ex[2]), float(ex[3])]},
                "gravel": gravel(ground.gravel)}
    raise ValueError(f"terrain {type(ground).__name__} cannot be drawn; allowed: FlatGround, "
                     "GravelGround, PlankToGravel (sole_fem.ground)")


def _ground_object(terrain):
    """The ``sole_fem.ground`` object behind ``terrain`` ("flat", a Ground or a
    ``cosim.terrain`` HeightField)."""
    from cosim.terrain import HeightField
    from sole_fem.ground import FlatGround

    if isinstance(terrain, str):
        if terrain != "flat":
            raise ValueError(f"terrain {terrain!r} is unknown; allowed: 'flat' or a "
                             "sole_fem.ground object")
        return FlatGround()
    if isinstance(terrain, HeightField):
        g = getattr(terrain, "ground", None)
        if g is None and terrain.flat:
            return FlatGround(z=terrain.z0)
        if g is None:
            raise ValueError("terrain: this height field keeps no sole_fem.ground object to draw")
        return g
    return terrain


def _verdict(summary: dict, fall: dict | None) -> dict:
    if summary.get("success"):
        text, kind = "walks: plan completed", "ok"
    elif fall is not None:
        text, kind = f"falls at {fall['t']:.2f} s", "fall"
    else:
        text, kind = "fails", "fail"
    rows = []
    for key, label, scale, unit in METRIC_ROWS:
        v = _num(summary.get(key))
        if v is not None:
            rows.append([label, f"{v * scale:.2f} {unit}".strip()])
    return {"text": text, "kind": kind, "failure": str(summary.get("failure") or ""),
            "error": str(summary.get("error") or ""), "metrics": rows}


def _fall(log: dict, summary: dict) -> dict | None:
    if not summary.get("fell"):
        return None
    fh = _num(summary.get("fall_height_m"))
    if fh is None:
        sc = _scenario(summary)
        fh = sc.fall_height if sc is not None else 0.5
    z = np.asarray(log["truth.pelvis_pos"], float)[:, 2]
    below = np.flatnonzero(z < fh)
    k = int(below[0]) if len(below) else int(np.argmin(z))
    pel = np.asarray(log["truth.pelvis_pos"], float)[k]
    return {"t": float(log["truth.t"][k]), "tick": k, "xy": [float(pel[0]), float(pel[1])],
            "fall_height_m": fh}


def _labels(values) -> tuple[list, np.ndarray]:
    vals = [str(v) for v in np.asarray(values).tolist()]
    names = sorted(set(vals))
    lut = {n: i for i, n in enumerate(names)}
    return names, np.array([lut[v] for v in vals], np.uint8)


# ----------------------------------------------------------------------------- assembly


def build_replay(source, terrain=None, sole_model=None, hz: float = REPLAY_HZ) -> dict:
    """The replay scene of ``source`` (a run folder or a ``RunResult``) as a
    JSON-ready dict. ``terrain``: the run's ``sole_fem.ground`` object (default:
    rebuilt from the run's scenario); ``sole_model``: the bed sole's ``SoleModel``
    (default: the scenario's, else ``SoleModel.default()``); ``hz``: frames per
    second, at most 50."""
    log, summary = _source(source)
    missing = [k for k in REQUIRED if k not in log]
    if missing:
        raise ValueError(f"the run log lacks {', '.join(missing)} (written by cosim.loop: "
                         "truth.pelvis_pos, truth.pelvis_R and truth.q pose the robot)")
    if len(log["truth.t"]) == 0:
        raise ValueError("the run log has no ticks: nothing to replay")
    ground = _ground_object(_resolve_terrain(summary, terrain))
    if sole_model is None:
        sc = _scenario(summary)
        if sc is not None:
            sole_model = sc.build_sole_model()
    idx = _frames(log, summary, hz)
    t = np.asarray(log["truth.t"], float)
    names, pos, quat, table = body_poses(log, idx)
    js = [names.index(n) for n in SOLE_FRAMES]
    Rs = np.array([[_rot_from_quat(*quat[i, j]) for j in js] for i in range(len(idx))])
    ps = pos[:, js, :]
    sole_kind = str(summary.get("sole", "bed"))
    if sole_kind not in ("bed", "rigid", "ffrf"):
        raise ValueError(f"summary sole {sole_kind!r} is unknown; allowed: bed, rigid, ffrf")
    sole, sole_note = _sole_points(sole_kind, sole_model)
    comp = np.stack([_compression(ground, sole, Rs[:, f], ps[:, f]) for f in range(2)], axis=1)
    # colour scale: the 99.5th percentile of the points in contact (one stone under one
    # point would otherwise wash out the rest); deeper points saturate at red
    pos_c = comp[comp > 0]
    c_max = float(comp.max()) if pos_c.size else 0.0
    c_scale = float(np.percentile(pos_c, 99.5)) if pos_c.size else 1e-3
    comp_q = np.round(np.minimum(comp / c_scale, 1.0) * 255.0).astype(np.uint8)
    count, hull = _support(log, idx, Rs, ps, sole)

    def sig(key, cols=None):
        if key not in log:
            return None
        a = np.asarray(log[key], float)[idx]
        return a if cols is None else a[:, :cols]

    def on_ground(xy):
        if xy is None:
            return None
        z = ground.height(xy[:, 0], xy[:, 1]) + 0.002
        return np.column_stack([xy, z])

    markers = {
        "com": _pack(sig("truth.com")),
        "cop": _pack(np.stack([sig(f"truth.{f}.cop") for f in FEET], axis=1)),
        "force": _pack(np.stack([sig(f"truth.{f}.force") for f in FEET], axis=1)),
        "support_count": _pack(count, "u1"),
        "support": _pack(hull),
    }
    for name, key in (("com_ref", "ctrl.com_ref"),):
        a = sig(key, 3)
        if a is not None:
            markers[name] = _pack(a)
    for name, key in (("zmp_meas", "ctrl.zmp_meas"), ("zmp_ref", "ctrl.zmp_ref")):
        a = on_ground(sig(key, 2))
        if a is not None:
            markers[name] = _pack(a)
    phases = None
    if "ctrl.phase" in log and "ctrl.stance" in log:
        ph = np.char.add(np.char.add(np.asarray(log["ctrl.phase"]).astype(str)[idx], " / stance "),
                         np.asarray(log["ctrl.stance"]).astype(str)[idx])
        names_ph, codes = _labels(ph)
        phases = {"names": names_ph, "codes": _pack(codes, "u1")}
    fall = _fall(log, summary)
    nsc = np.flatnonzero(np.asarray(log.get("truth.non_sole_contact", np.zeros(len(t))), bool))
    com_all = np.asarray(log["truth.com"], float)
    xy = np.vstack([ps[:, :, :2].reshape(-1, 2), com_all[:, :2]])
    xy_range = ((float(np.nanmin(xy[:, 0])), float(np.nanmax(xy[:, 0]))),
                (float(np.nanmin(xy[:, 1])), float(np.nanmax(xy[:, 1]))))
    bodies = [{"name": b.name, "box": [float(v) for v in b.box],
               "center": [float(v) for v in b.com], "side": _side(b.name)} for b in table.bodies]
    return {
        "format": "softsole-replay/1",
        "three": THREE_VERSION,
        "run": {k: summary.get(k) for k in ("scenario", "mode", "sole", "seed", "terrain")},
        "verdict": _verdict(summary, fall),
        "fall": fall,
        "non_sole_contact_t": float(t[nsc[0]]) if len(nsc) else None,
        "hz": float(hz),
        "t": _pack(t[idx], "f8"),
        "ticks": _pack(idx, "i4"),
        "duration": float(t[-1]),
        "bodies": bodies,
        "frames_names": names,
        "pos": _pack(pos),
        "quat": _pack(quat),
        "sole": {"kind": sole_kind, "note": sole_note, "length": float(sole.length),
                 "width": float(sole.width), "thickness": float(sole.thickness),
                 "points": _pack(sole.p_normal), "compression": _pack(comp_q, "u1"),
                 "compression_max_m": c_max, "compression_scale_m": c_scale,
                 "pitch": [float(sole.length / max(1, len(set(np.round(sole.p_normal[:, 0], 6))))),
                           float(sole.width / max(1, len(set(np.round(sole.p_normal[:, 1], 6)))))]},
        "markers": markers,
        "force_scale_m_per_n": FORCE_SCALE,
        "paths": {"com": _pack(com_all[idx]),
                  **({"com_ref": _pack(np.asarray(log["ctrl.com_ref"], float)[idx, :3])}
                     if "ctrl.com_ref" in log else {})},
        "phases": phases,
        "terrain": _terrain_scene(ground, xy_range),
    }


def _rot_from_quat(x, y, z, w) -> np.ndarray:
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _json_script(obj) -> str:
    """JSON safe inside a <script> element ("</" cannot close it)."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def _libs() -> dict:
    out = {}
    for key, name in THREE_FILES.items():
        p = ASSETS / "three" / name
        if not p.is_file():
            raise ValueError(f"the replay needs {p} (three.js {THREE_VERSION}, shipped with "
                             "softsole); reinstall the package")
        out[key] = _pack_text(p.read_text(encoding="utf-8"))
    return out


def replay_html(scene: dict) -> str:
    """The self-contained page for ``scene`` (from :func:`build_replay`)."""
    template = (ASSETS / "replay.html").read_text(encoding="utf-8")
    app = (ASSETS / "replay.js").read_text(encoding="utf-8")
    title = " ".join(str(scene["run"].get(k)) for k in ("scenario", "mode", "sole"))
    parts = {
        "{{TITLE}}": f"softsole replay: {title}".replace("<", "&lt;"),
        "{{LIBS}}": _json_script(_libs()),
        "{{SCENE}}": _json_script(scene),
        "{{APP}}": app.replace("</script", "<\\/script"),
    }
    for key in parts:
        if template.count(key) != 1:
            raise RuntimeError(f"replay template: {key} must appear once")
    for key, value in parts.items():
        template = template.replace(key, value)
    return template


def write_replay(source, path=None, terrain=None, sole_model=None, hz: float = REPLAY_HZ) -> Path:
    """Build the replay of ``source`` (a run folder or a ``RunResult``) and write it
    atomically to ``path`` (default ``<run folder>/replay.html``). Returns the path."""
    if path is None:
        if isinstance(source, (str, Path)):
            path = Path(source) / "replay.html"
        elif getattr(source, "out_dir", None) is not None:
            path = Path(source.out_dir) / "replay.html"
        else:
            raise ValueError("path: a RunResult without out_dir needs an explicit path")
    scene = build_replay(source, terrain=terrain, sole_model=sole_model, hz=hz)
    return Path(write_text(path, replay_html(scene)))
