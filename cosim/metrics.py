"""Walk metrics: success, tracking errors, ZMP margin, speed.

Computed after a run from the logged ground truth of the simulator (which the
controller never sees) and the controller's own log. Everything is horizontal
(world x, y) unless said otherwise; lengths in m, times in s.

Inputs (numpy arrays, one row per controller tick, all sampled at the same
instants ``t``):

``truth``
    ``t`` (T,), ``com`` (T, 3) true centre of mass in W, ``pelvis_pos`` (T, 3),
    ``non_sole_contact`` (T,) bool, and per foot ``f`` in ("right", "left"):
    ``{f}.sole_pos`` (T, 3) and ``{f}.sole_R`` (T, 3, 3) pose of the sole frame in
    W (centre of the rigid foot's bottom face), ``{f}.force`` (T, 3) total
    contact force on the sole in W (N), ``{f}.cop`` (T, 3) its centre of pressure
    on the terrain in W.
``ctrl``
    the controller's log: at least ``com_ref`` (T, 2|3) and ``zmp_ref`` (T, 2|3),
    the WPG references, in W.

Definitions:

- *measured ZMP*: the centre of pressure of all contact forces of both soles,
  ``Σ f_z,i cop_i / Σ f_z,i`` (what a force plate under the robot reports),
  defined when ``Σ f_z,i > min_total_fz``.
- *true support polygon*: convex hull (in x, y) of the footprints
  (``foot_length`` × ``foot_width`` rectangles centred on the sole frame, at the
  sole's true pose) of the feet carrying more than ``min_foot_fz``.
- ``max_zmp_outside_support_m``: the largest distance outside that polygon of the
  ZMP the robot *measures* (the controller's ``zmp_meas``, from its ankle F/T
  sensors; the true ZMP when the log lacks it), 0 when it stays inside. (The
  true ZMP of the contact forces cannot leave the contact area, so this catches
  sensing/estimation errors and a foot that has slid or tipped away from where
  the robot thinks it is.)
- ``min_zmp_margin_m``: the smallest signed distance of the *true* ZMP to the
  edge of the true support polygon (> 0 inside; ≈ 0 means the robot is tipping
  over an edge of its feet).
- ``com_rms_error_m`` / ``zmp_rms_error_m``: RMS over ticks of the horizontal
  distance true COM → ``com_ref`` and measured ZMP → ``zmp_ref``.
- ``observer_com_rms_error_m``: RMS of controller's COM estimate → true COM
  (the paper reports a ~2 cm static observer bias), when the log has ``com_meas``.
- ``fell``: the pelvis went below ``fall_height``.
- ``success``: the plan was completed, the robot did not fall, nothing but the
  soles touched the ground, and the final true COM is within
  ``final_com_tolerance`` of the plan's final COM (horizontally).
- ``rtf``: simulated seconds per wall-clock second.

Stabilizer metrics (``walk_metrics``, docs/stabilizer.md §7), from the ground truth unless
said otherwise:

- ``landing_errors_m``: per footstep of the plan, in order, the horizontal distance
  between where the foot really landed (its sole frame when the true contact force
  first exceeds half the weight after a swing: a bounce at touchdown does not count)
  and the planned footstep; ``max_landing_error_m`` their maximum.
- ``final_feet_drift_m``: the larger horizontal distance of a final foot (true, at the
  end) from its planned final pose: the world-frame drift of the walk.
- ``final_com_error_feet_m``: the final true COM against the middle of the *true* final
  feet (the COM error relative to the actual support).
- ``anchor_rms_error_m``: RMS of the controller's anchor (``anchor_*`` log, x, y) of each
  loaded foot against that foot's true sole position (the odometry's error).
- ``tilt_clamp_fraction``: fraction of loaded foot-ticks (support foot with measured
  F_z > 10 N) at which the admittance's tilt-rate clamp (θ_x or θ_y rate) bound;
  ``tilt_clamp_fraction_low_load`` the same over the foot-ticks at 10–135 N
  (below F_z0/√2, where the paper's law is unstable on a linear sole).
- ``fallback_events``: mode changes of the fallback supervisor; ``final_mode`` the last.
- ``tp_estimate_s`` / ``tp_estimate_iqr_s``: median and interquartile range of the online
  T_p estimate over the walk once it has left its prior (NaN if not estimated).

Public API: ``compute_metrics(...) -> Metrics``, ``measured_zmp``,
``footprint_corners``, ``convex_hull``, ``distance_outside``, ``support_margin``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from sole_fem.gait import SIDES

FEET = SIDES  # sole_fem.gait: the one list of sides
#: Defaults (HRP-4 foot; see RobotTable.foot).
FOOT_LENGTH = 0.224
FOOT_WIDTH = 0.13


@dataclass
class Metrics:
    """Outcome of one walk (see module docstring for definitions and units)."""

    success: bool
    fell: bool
    plan_completed: bool
    non_sole_contact: bool
    final_com_error_m: float
    com_rms_error_m: float
    zmp_rms_error_m: float
    max_zmp_outside_support_m: float
    observer_com_rms_error_m: float
    min_zmp_margin_m: float
    min_pelvis_height_m: float
    sim_time_s: float
    wall_time_s: float
    rtf: float
    failure: str
    landing_errors_m: list = field(default_factory=list)
    max_landing_error_m: float = float("nan")
    final_feet_drift_m: float = float("nan")
    final_com_error_feet_m: float = float("nan")
    anchor_rms_error_m: float = float("nan")
    tilt_clamp_fraction: float = float("nan")
    tilt_clamp_fraction_low_load: float = float("nan")
    fallback_events: int = 0
    final_mode: str = "nominal"
    tp_estimate_s: float = float("nan")
    tp_estimate_iqr_s: float = float("nan")

    def to_dict(self) -> dict:
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, (np.floating, np.bool_)):
                d[k] = v.item()
            if isinstance(v, float) and not np.isfinite(v):
                d[k] = None  # JSON has no NaN
        return d


def measured_zmp(force_r, cop_r, force_l, cop_l, min_total_fz=20.0) -> np.ndarray:
    """ZMP (T, 2) of both soles' contact forces; NaN where Σ f_z ≤ min_total_fz (N)."""
    fr = np.clip(np.asarray(force_r, float)[:, 2], 0.0, None)
    fl = np.clip(np.asarray(force_l, float)[:, 2], 0.0, None)
    cr = np.nan_to_num(np.asarray(cop_r, float)[:, :2])
    cl = np.nan_to_num(np.asarray(cop_l, float)[:, :2])
    total = fr + fl
    out = np.full((len(total), 2), np.nan)
    ok = total > min_total_fz
    out[ok] = (fr[ok, None] * cr[ok] + fl[ok, None] * cl[ok]) / total[ok, None]
    return out


def footprint_corners(sole_pos, sole_R, length=FOOT_LENGTH, width=FOOT_WIDTH) -> np.ndarray:
    """The 4 footprint corners (4, 2) in W x, y of a sole frame at (p (3,), R (3, 3))."""
    hl, hw = 0.5 * length, 0.5 * width
    local = np.array([[hl, hw, 0.0], [-hl, hw, 0.0], [-hl, -hw, 0.0], [hl, -hw, 0.0]])
    return (np.asarray(sole_pos, float) + local @ np.asarray(sole_R, float).T)[:, :2]


def convex_hull(points) -> np.ndarray:
    """Counter-clockwise convex hull (k, 2) of 2-D points (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.asarray(points, float).round(12))))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, ...]] = []
    upper: list[tuple[float, ...]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def distance_outside(point, hull) -> float:
    """Distance (m) of a 2-D point outside a CCW convex polygon; 0 inside or on it."""
    p = np.asarray(point, float)
    h = np.asarray(hull, float)
    n = len(h)
    if n == 0:
        return float("nan")
    if n == 1:
        return float(np.linalg.norm(p - h[0]))
    inside = True
    best = np.inf
    for i in range(n):
        a, b = h[i], h[(i + 1) % n]
        e = b - a
        if n > 2 and e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0]) < 0:
            inside = False
        s = np.clip(np.dot(p - a, e) / max(np.dot(e, e), 1e-300), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(p - (a + s * e))))
    if n > 2 and inside:
        return 0.0
    return best


def support_margin(point, hull) -> float:
    """Signed distance (m) of a 2-D point to the edge of a CCW convex polygon:
    > 0 inside (distance to the nearest edge), < 0 outside."""
    out = distance_outside(point, hull)
    if out > 0 or len(hull) < 3:
        return -out
    p = np.asarray(point, float)
    h = np.asarray(hull, float)
    best = np.inf
    for i in range(len(h)):
        a, b = h[i], h[(i + 1) % len(h)]
        e = b - a
        s = np.clip(np.dot(p - a, e) / max(np.dot(e, e), 1e-300), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(p - (a + s * e))))
    return best


def _rms(x) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def compute_metrics(
    truth: dict,
    ctrl: dict,
    final_com_ref,
    plan_completed: bool,
    wall_time_s: float,
    fall_height: float = 0.5,
    final_com_tolerance: float = 0.05,
    foot_length: float = FOOT_LENGTH,
    foot_width: float = FOOT_WIDTH,
    min_foot_fz: float = 10.0,
    min_total_fz: float = 20.0,
    sim_time_s: float | None = None,
) -> Metrics:
    """Metrics of one run from its logs (see module docstring). Forces in N.

    ``sim_time_s`` is the simulated duration (default: span of ``truth['t']``).
    """
    t = np.asarray(truth["t"], float)
    if t.ndim != 1 or t.size == 0:
        raise ValueError("truth['t'] must be a non-empty 1-D array of tick times (s)")
    n = t.size
    for key in ("com_ref", "zmp_ref"):
        if key not in ctrl:
            raise ValueError(f"controller log lacks {key!r}; needed for the metrics")
        if len(ctrl[key]) != n:
            raise ValueError(
                f"controller log {key!r} has {len(ctrl[key])} rows but the ground truth has {n}: "
                "both must be sampled at the same ticks"
            )
    com = np.asarray(truth["com"], float)[:, :2]
    pelvis_z = np.asarray(truth["pelvis_pos"], float)[:, 2]
    min_pelvis = float(np.min(pelvis_z))
    fell = bool(min_pelvis < fall_height)
    other_contact = bool(np.any(np.asarray(truth["non_sole_contact"], bool)))

    com_ref = np.asarray(ctrl["com_ref"], float)[:, :2]
    zmp_ref = np.asarray(ctrl["zmp_ref"], float)[:, :2]
    com_err = np.linalg.norm(com - com_ref, axis=1)
    zmp = measured_zmp(truth["right.force"], truth["right.cop"], truth["left.force"], truth["left.cop"], min_total_fz)
    zmp_err = np.linalg.norm(zmp - zmp_ref, axis=1)

    zmp_seen = zmp
    if "zmp_meas" in ctrl and len(ctrl["zmp_meas"]) == n:
        zmp_seen = np.asarray(ctrl["zmp_meas"], float)[:, :2]
    outside = np.full(n, np.nan)
    margin = np.full(n, np.nan)
    for k in range(n):
        corners = [
            footprint_corners(truth[f"{f}.sole_pos"][k], truth[f"{f}.sole_R"][k], foot_length, foot_width)
            for f in FEET
            if truth[f"{f}.force"][k][2] > min_foot_fz
        ]
        if not corners:
            continue
        hull = convex_hull(np.vstack(corners))
        if np.all(np.isfinite(zmp_seen[k])):
            outside[k] = distance_outside(zmp_seen[k], hull)
        if np.all(np.isfinite(zmp[k])):
            margin[k] = support_margin(zmp[k], hull)
    finite = outside[np.isfinite(outside)]
    max_out = float(finite.max()) if finite.size else float("nan")
    finite = margin[np.isfinite(margin)]
    min_margin = float(finite.min()) if finite.size else float("nan")

    obs_err = float("nan")
    if "com_meas" in ctrl and len(ctrl["com_meas"]) == n:
        obs_err = _rms(np.linalg.norm(np.asarray(ctrl["com_meas"], float)[:, :2] - com, axis=1))

    final_err = float(np.linalg.norm(com[-1] - np.asarray(final_com_ref, float)[:2]))
    if sim_time_s is None:
        sim_time_s = float(t[-1] - t[0]) if n > 1 else 0.0
    sim_time = float(sim_time_s)
    rtf = sim_time / wall_time_s if wall_time_s > 0 else float("nan")

    reasons = []
    if not plan_completed:
        reasons.append("plan not completed")
    if fell:
        reasons.append(f"fell (pelvis {min_pelvis:.3f} m < {fall_height} m)")
    if other_contact:
        reasons.append("a body other than the soles touched the ground")
    if not final_err <= final_com_tolerance:
        reasons.append(f"final COM {final_err * 100:.1f} cm from the plan's end (> {final_com_tolerance * 100:.0f} cm)")
    success = not reasons
    return Metrics(
        success=success,
        fell=fell,
        plan_completed=bool(plan_completed),
        non_sole_contact=other_contact,
        final_com_error_m=final_err,
        com_rms_error_m=_rms(com_err),
        zmp_rms_error_m=_rms(zmp_err),
        max_zmp_outside_support_m=max_out,
        observer_com_rms_error_m=obs_err,
        min_zmp_margin_m=min_margin,
        min_pelvis_height_m=min_pelvis,
        sim_time_s=sim_time,
        wall_time_s=float(wall_time_s),
        rtf=float(rtf),
        failure="; ".join(reasons),
    )


def _landings(fz: np.ndarray, fz_on: float) -> list:
    """Tick indices at which a foot lands: its force first exceeds ``fz_on`` (N) after
    having been below 5 N (in the air)."""
    out, airborne = [], False
    for k, f in enumerate(fz):
        if f < 5.0:
            airborne = True
        elif airborne and f > fz_on:
            out.append(k)
            airborne = False
    return out


def walk_metrics(
    truth: dict, ctrl: dict, plan, events=(), landing_fz: float = 25.0, dt: float = 0.005, fz0: float = 191.3
) -> dict:
    """The stabilizer metrics of the module docstring (a dict of ``Metrics`` fields).

    plan: the run's ``FootstepPlan``; events: the controller's event list; fz0: half the
    weight (N); landing_fz: the load (N) above which a foot counts as loaded."""
    out: dict = {}
    n = len(truth["t"])
    steps = list(plan.steps)
    errs: list = [None] * len(steps)
    for foot in FEET:
        idx = [i for i, s in enumerate(steps) if s.side == foot]
        lands = _landings(np.asarray(truth[f"{foot}.force"], float)[:, 2], fz0)
        for i, k in zip(idx, lands):
            p = np.asarray(truth[f"{foot}.sole_pos"][k], float)
            errs[i] = float(np.hypot(p[0] - steps[i].x, p[1] - steps[i].y))
    out["landing_errors_m"] = errs
    done = [e for e in errs if e is not None]
    out["max_landing_error_m"] = float(max(done)) if done else float("nan")
    final = plan.final_feet()
    drift = []
    feet_final = []
    for foot, pose in zip(FEET, final):
        p = np.asarray(truth[f"{foot}.sole_pos"][-1], float)
        feet_final.append(p[:2])
        drift.append(float(np.hypot(p[0] - pose[0], p[1] - pose[1])))
    out["final_feet_drift_m"] = max(drift)
    com = np.asarray(truth["com"], float)
    out["final_com_error_feet_m"] = float(np.linalg.norm(com[-1, :2] - 0.5 * (feet_final[0] + feet_final[1])))
    if "anchor_right" in ctrl and len(ctrl["anchor_right"]) == n:
        e = []
        for foot in FEET:
            a = np.asarray(ctrl[f"anchor_{foot}"], float)[:, :2]
            p = np.asarray(truth[f"{foot}.sole_pos"], float)[:, :2]
            loaded = np.asarray(truth[f"{foot}.force"], float)[:, 2] > landing_fz
            e.append(np.linalg.norm(a - p, axis=1)[loaded])
        out["anchor_rms_error_m"] = _rms(np.concatenate(e))
    if "adm_clamp_right" in ctrl and len(ctrl["adm_clamp_right"]) == n:
        tilt = (1 << 3) | (1 << 4)
        hits = loaded_n = low_hits = low_n = 0
        for foot in FEET:
            clamp = np.asarray(ctrl[f"adm_clamp_{foot}"], float).astype(np.int64)
            fz = np.asarray(ctrl[f"fz_meas_{foot}"], float)
            support = np.asarray(ctrl[f"contact_ref_{foot}"], bool)
            loaded = support & (fz > 10.0)
            low = loaded & (fz <= fz0 / np.sqrt(2.0))
            bound = (clamp & tilt) != 0
            hits += int(np.sum(bound & loaded))
            loaded_n += int(np.sum(loaded))
            low_hits += int(np.sum(bound & low))
            low_n += int(np.sum(low))
        out["tilt_clamp_fraction"] = hits / loaded_n if loaded_n else float("nan")
        out["tilt_clamp_fraction_low_load"] = low_hits / low_n if low_n else float("nan")
    modes = [e for e in events if e.get("event") == "mode"]
    out["fallback_events"] = len(modes)
    out["final_mode"] = modes[-1]["mode"] if modes else "nominal"
    if "tp_est" in ctrl and len(ctrl["tp_est"]) == n:
        tp = np.asarray(ctrl["tp_est"], float)
        tp = tp[np.isfinite(tp)]
        if tp.size and np.ptp(tp) > 0:
            moved = tp[np.argmax(tp != tp[0]) :]
            q1, q2, q3 = np.percentile(moved, [25, 50, 75])
            out["tp_estimate_s"] = float(q2)
            out["tp_estimate_iqr_s"] = float(q3 - q1)
    return out
