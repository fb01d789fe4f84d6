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
- each sole: for ``bed`` / ``rigid`` its foam block and contact points
  (``cosim.soles``: 12 x 7 for the bed sole, 13 x 8 for the rigid foot) coloured by
  compression, the contact model's own penetration ``d = (h - p_z) n_z`` of each point
  against the terrain, computed from the logged sole pose. For ``ffrf`` and ``modal``
  the *deformed* foam (``cosim.replay_flexible``): its FEM boundary surface moved by
  the logged modal coordinates (``truth.<foot>.sole_modal``) at every frame, the
  bottom face's 24 x 14 nodes coloured by the foam's compression there (a log without
  modal coordinates, from before they were logged, gets the undeformed 12 x 7 grid
  and its interference with the terrain, and the page says so);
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

Modules: ``cosim.replay_source`` (the run folder or ``RunResult``),
``cosim.replay_geometry`` (poses, soles, support polygon, terrain),
``cosim.replay_flexible`` (the flexible soles' deformed foam),
``cosim.replay_page`` (packing, three.js, the HTML); this one builds the scene.

Public API: ``build_replay``, ``write_replay``, ``replay_html``, ``load_run``,
``REPLAY_HZ``, ``THREE_VERSION``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cosim.replay_flexible import flexible_sole
from cosim.replay_geometry import (
    SOLE_FRAMES,
    body_poses,
    body_side,
    compression,
    ground_object,
    rot_from_quat,
    sole_points,
    support,
    terrain_scene,
)
from cosim.replay_page import THREE_VERSION, pack, replay_html
from cosim.replay_source import load_run, resolve_terrain, run_source, scenario_of_run
from cosim.scenario_schema import SOLE_KINDS
from sole_fem.atomic import write_text
from sole_fem.gait import SIDES as FEET

__all__ = ["build_replay", "write_replay", "replay_html", "load_run", "REPLAY_HZ", "THREE_VERSION"]

REPLAY_HZ = 50.0  # frames per second, and the most allowed
FORCE_SCALE = 0.001  # m of arrow per N
FLEXIBLE_NOTE = "compression of the deformed foam at its bottom nodes (the FEM mesh's)"
REQUIRED = (
    "truth.t",
    "truth.pelvis_pos",
    "truth.pelvis_R",
    "truth.q",
    "truth.com",
    "truth.right.force",
    "truth.right.cop",
    "truth.right.n_contacts",
    "truth.left.force",
    "truth.left.cop",
    "truth.left.n_contacts",
)
METRIC_ROWS = (  # (summary key, label, scale, unit)
    ("com_rms_error_m", "COM RMS error", 100.0, "cm"),
    ("zmp_rms_error_m", "ZMP RMS error", 100.0, "cm"),
    ("final_com_error_m", "final COM error", 100.0, "cm"),
    ("min_zmp_margin_m", "min ZMP margin", 100.0, "cm"),
    ("min_pelvis_height_m", "min pelvis height", 1.0, "m"),
    ("sim_time_s", "simulated", 1.0, "s"),
    ("rtf", "real-time factor", 1.0, ""),
)


def _num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _frames(log: dict, summary: dict, hz: float) -> np.ndarray:
    if isinstance(hz, bool) or not isinstance(hz, (int, float)) or not (0 < hz <= REPLAY_HZ):
        raise ValueError(f"hz {hz!r} is invalid; allowed: a rate in (0, {REPLAY_HZ:g}] frames/s")
    t = np.asarray(log["truth.t"], float)
    dt = _num(summary.get("control_period_s"))
    if dt is None or dt <= 0:
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / hz
    stride = max(1, int(math.ceil(1.0 / (hz * dt) - 1e-9)))
    return np.arange(0, len(t), stride)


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
    return {
        "text": text,
        "kind": kind,
        "failure": str(summary.get("failure") or ""),
        "error": str(summary.get("error") or ""),
        "metrics": rows,
    }


def _fall(log: dict, summary: dict) -> dict | None:
    if not summary.get("fell"):
        return None
    fh = _num(summary.get("fall_height_m"))
    if fh is None:
        sc = scenario_of_run(summary)
        fh = sc.fall_height if sc is not None else 0.5
    z = np.asarray(log["truth.pelvis_pos"], float)[:, 2]
    below = np.flatnonzero(z < fh)
    k = int(below[0]) if len(below) else int(np.argmin(z))
    pel = np.asarray(log["truth.pelvis_pos"], float)[k]
    return {"t": float(log["truth.t"][k]), "tick": k, "xy": [float(pel[0]), float(pel[1])], "fall_height_m": fh}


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
    log, summary = run_source(source)
    missing = [k for k in REQUIRED if k not in log]
    if missing:
        raise ValueError(
            f"the run log lacks {', '.join(missing)} (written by cosim.loop: "
            "truth.pelvis_pos, truth.pelvis_R and truth.q pose the robot)"
        )
    if len(log["truth.t"]) == 0:
        raise ValueError("the run log has no ticks: nothing to replay")
    ground = ground_object(resolve_terrain(summary, terrain))
    if sole_model is None:
        sc = scenario_of_run(summary)
        if sc is not None:
            sole_model = sc.build_sole_model()
    idx = _frames(log, summary, hz)
    t = np.asarray(log["truth.t"], float)
    names, pos, quat, table = body_poses(log, idx)
    js = [names.index(n) for n in SOLE_FRAMES]
    Rs = np.array([[rot_from_quat(*quat[i, j]) for j in js] for i in range(len(idx))])
    ps = pos[:, js, :]
    sole_kind = str(summary.get("sole", "bed"))
    if sole_kind not in SOLE_KINDS:
        raise ValueError(f"summary sole {sole_kind!r} is unknown; allowed: {', '.join(SOLE_KINDS)}")
    sole, sole_note = sole_points(sole_kind, sole_model)
    flex = flexible_sole(log, summary, idx) if sole_kind in ("ffrf", "modal") else None
    if flex is not None:  # the deformed foam: its bottom nodes are the points
        points, comp, sole_note = flex["points"], flex["compression"], FLEXIBLE_NOTE
    else:
        points = sole.p_normal
        comp = np.stack([compression(ground, sole, Rs[:, f], ps[:, f]) for f in range(2)], axis=1)
    # colour scale: the 99.5th percentile of the points in contact (one stone under one
    # point would otherwise wash out the rest); deeper points saturate at red
    pos_c = comp[comp > 0]
    c_max = float(comp.max()) if pos_c.size else 0.0
    c_scale = float(np.percentile(pos_c, 99.5)) if pos_c.size else 1e-3
    comp_q = np.round(np.minimum(comp / c_scale, 1.0) * 255.0).astype(np.uint8)
    count, hull = support(log, idx, Rs, ps, sole)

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
        "com": pack(sig("truth.com")),
        "cop": pack(np.stack([sig(f"truth.{f}.cop") for f in FEET], axis=1)),
        "force": pack(np.stack([sig(f"truth.{f}.force") for f in FEET], axis=1)),
        "support_count": pack(count, "u1"),
        "support": pack(hull),
    }
    for name, key in (("com_ref", "ctrl.com_ref"),):
        a = sig(key, 3)
        if a is not None:
            markers[name] = pack(a)
    for name, key in (("zmp_meas", "ctrl.zmp_meas"), ("zmp_ref", "ctrl.zmp_ref")):
        a = on_ground(sig(key, 2))
        if a is not None:
            markers[name] = pack(a)
    phases = None
    if "ctrl.phase" in log and "ctrl.stance" in log:
        ph = np.char.add(
            np.char.add(np.asarray(log["ctrl.phase"]).astype(str)[idx], " / stance "),
            np.asarray(log["ctrl.stance"]).astype(str)[idx],
        )
        names_ph, codes = _labels(ph)
        phases = {"names": names_ph, "codes": pack(codes, "u1")}
    fall = _fall(log, summary)
    nsc = np.flatnonzero(np.asarray(log.get("truth.non_sole_contact", np.zeros(len(t))), bool))
    com_all = np.asarray(log["truth.com"], float)
    xy = np.vstack([ps[:, :, :2].reshape(-1, 2), com_all[:, :2]])
    xy_range = (
        (float(np.nanmin(xy[:, 0])), float(np.nanmax(xy[:, 0]))),
        (float(np.nanmin(xy[:, 1])), float(np.nanmax(xy[:, 1]))),
    )
    bodies = [
        {
            "name": b.name,
            "box": [float(v) for v in b.box],
            "center": [float(v) for v in b.com],
            "side": body_side(b.name),
        }
        for b in table.bodies
    ]
    return {
        "format": "softsole-replay/1",
        "three": THREE_VERSION,
        "run": {k: summary.get(k) for k in ("scenario", "mode", "sole", "seed", "terrain")},
        "verdict": _verdict(summary, fall),
        "fall": fall,
        "non_sole_contact_t": float(t[nsc[0]]) if len(nsc) else None,
        "hz": float(hz),
        "t": pack(t[idx], "f8"),
        "ticks": pack(idx, "i4"),
        "duration": float(t[-1]),
        "bodies": bodies,
        "frames_names": names,
        "pos": pack(pos),
        "quat": pack(quat),
        "sole": {
            "kind": sole_kind,
            "note": sole_note,
            "length": float(sole.length),
            "width": float(sole.width),
            "thickness": float(sole.thickness),
            "points": pack(points),
            "compression": pack(comp_q, "u1"),
            "compression_max_m": c_max,
            "compression_scale_m": c_scale,
            "pitch": [
                float(sole.length / max(1, len(set(np.round(points[:, 0], 6))))),
                float(sole.width / max(1, len(set(np.round(points[:, 1], 6))))),
            ],
            **({"surface": flex["surface"]} if flex is not None else {}),
        },
        "markers": markers,
        "force_scale_m_per_n": FORCE_SCALE,
        "paths": {
            "com": pack(com_all[idx]),
            **({"com_ref": pack(np.asarray(log["ctrl.com_ref"], float)[idx, :3])} if "ctrl.com_ref" in log else {}),
        },
        "phases": phases,
        "terrain": terrain_scene(ground, xy_range),
    }


def write_replay(source, path=None, terrain=None, sole_model=None, hz: float = REPLAY_HZ) -> Path:
    """Build the replay of ``source`` (a run folder or a ``RunResult``) and write it
    atomically to ``path`` (default ``<run folder>/replay.html``). Returns the path."""
    from cosim.run_result import RunResult

    if path is None:
        if isinstance(source, (str, Path)):
            path = Path(source) / "replay.html"
        elif isinstance(source, RunResult) and source.out_dir is not None:
            path = Path(source.out_dir) / "replay.html"
        else:
            raise ValueError("path: a RunResult without out_dir needs an explicit path")
    scene = build_replay(source, terrain=terrain, sole_model=sole_model, hz=hz)
    return Path(write_text(path, replay_html(scene)))
