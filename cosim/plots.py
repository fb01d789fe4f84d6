"""Figures of a walk: the paper's Fig. 8 and stick-figure snapshots, as PNGs.

All functions take a *run log*: the flat dict written by ``cosim.logs``
(``ctrl.*`` = the controller's log, ``truth.*`` = simulator ground truth,
``sensors.*``), so figures can be redrawn from ``log.npz`` alone
(``plot_run(read_npz(path), out_dir)``).

Files (paper Fig. 8 panels; "reference" = WPG (d), "control" = commanded (c),
"measured" = what the robot's sensors give through the controller's observer;
the simulator's true values are drawn thin and grey-dashed for comparison):

- ``fig8_zmp_com_x.png``, ``fig8_zmp_com_y.png`` — ZMP and COM along x / y (m);
- ``fig8_grf.png`` — vertical ground reaction force of each foot (N), reference
  against measured;
- ``fig8_cop.png`` — CoP of each foot, x and y (m, world), reference against
  measured;
- ``snapshots.png`` — the robot as a stick figure (side and front views) at
  evenly spaced times, from the logged true joint and base configurations
  through Pinocchio's frame placements, with the terrain profile under the feet;
- ``stabilizer.png`` — what the stabilizer knows and does (docs/stabilizer.md): the
  observer's COM error against the truth with the detected touchdowns, each foot's
  anchor against its true sole position while it carries load, the admittance's tilt
  rates with the ticks where the rate clamp bound, the fallback mode, and the online
  T_p estimate.

Public API: ``plot_run(log, out_dir, title="") -> list[Path]``,
``plot_fig8(...)``, ``plot_snapshots(...)``, ``plot_stabilizer(...)``. PNGs are written
atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.metrics import FEET, measured_zmp
from sole_fem.atomic import save_figure
from sole_fem.gait import Side, check_side


def _save(fig, path: Path) -> Path:
    return save_figure(fig, path, format="png", dpi=110)


def _get(log: dict, name: str):
    """The signal ``name`` of the run log as an array, or None if the log lacks it
    (a figure draws what the log has)."""
    return np.asarray(log[name]) if name in log else None


def foot_signal(log: dict, name: str, foot: Side):
    """The controller's per-foot signal ``ctrl.{name}_{foot}`` (the layout of
    ``walking_control.controller.LOG_KEYS``) as floats, or None when absent."""
    a = _get(log, f"ctrl.{name}_{check_side('foot', foot)}")
    return None if a is None else a.astype(float)


def _time(log: dict) -> np.ndarray:
    t = _get(log, "ctrl.t")
    if t is None:
        raise ValueError("the run log has no ctrl.t (the controller's tick times): cannot plot against time")
    return t.astype(float)


def _line(ax, t, y, axis, **kw):
    if y is None:
        return
    y = np.asarray(y, float)
    if y.ndim == 2:
        if y.shape[1] <= axis:
            return
        y = y[:, axis]
    n = min(len(t), len(y))
    ax.plot(t[:n], y[:n], **kw)


def _true_zmp(log: dict):
    keys = ["truth.right.force", "truth.right.cop", "truth.left.force", "truth.left.cop"]
    if not all(k in log for k in keys):
        return None
    return measured_zmp(*(log[k] for k in keys))


def plot_fig8(log: dict, out_dir, title: str = "") -> list[Path]:
    """Write the Fig. 8 PNGs (see module docstring); returns their paths."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    t = _time(log)
    zmp_true = _true_zmp(log)
    paths = []

    for axis, name in ((0, "x"), (1, "y")):
        fig, ax = plt.subplots(figsize=(9, 4.2))
        _line(ax, t, _get(log, "ctrl.zmp_ref"), axis, color="tab:blue", ls="--", label="ZMP reference")
        _line(ax, t, _get(log, "ctrl.zmp_cmd"), axis, color="tab:blue", lw=0.8, alpha=0.6, label="ZMP control")
        _line(ax, t, _get(log, "ctrl.zmp_meas"), axis, color="tab:blue", lw=1.4, label="ZMP measured")
        _line(ax, t, _get(log, "ctrl.com_ref"), axis, color="tab:red", ls="--", label="COM reference")
        _line(ax, t, _get(log, "ctrl.com_meas"), axis, color="tab:red", lw=1.4, label="COM measured (observer)")
        _line(
            ax, t, zmp_true, axis, color="0.45", lw=0.6, ls=":", alpha=0.7, zorder=1, label="ZMP true (contact forces)"
        )
        _line(ax, t, _get(log, "truth.com"), axis, color="0.2", lw=0.7, ls="-.", zorder=1, label="COM true")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{name} (m)")
        ax.set_title(f"ZMP and COM along {name}" + (f" — {title}" if title else ""))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2, loc="best")
        fig.tight_layout()
        paths.append(_save(fig, out / f"fig8_zmp_com_{name}.png"))

    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, foot in zip(axes, FEET):
        _line(ax, t, foot_signal(log, "fz_ref", foot), 0, color="tab:green", ls="--", label="reference")
        _line(ax, t, foot_signal(log, "fz_cmd", foot), 0, color="tab:green", lw=0.8, alpha=0.6, label="control")
        _line(ax, t, foot_signal(log, "fz_meas", foot), 0, color="tab:green", lw=1.4, label="measured (F/T sensor)")
        f_true = _get(log, f"truth.{foot}.force")
        _line(
            ax, t, None if f_true is None else f_true[:, 2], 0, color="0.3", lw=0.7, ls=":", label="true contact force"
        )
        ax.set_ylabel(f"{foot} foot F_z (N)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].set_title("Vertical ground reaction force" + (f" — {title}" if title else ""))
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    paths.append(_save(fig, out / "fig8_grf.png"))

    fig, axes = plt.subplots(2, 2, figsize=(10, 5.5), sharex=True)
    for col, foot in enumerate(FEET):
        cop_true = _get(log, f"truth.{foot}.cop")
        f_true = _get(log, f"truth.{foot}.force")
        if cop_true is not None and f_true is not None:
            cop_true = np.where(f_true[:, 2:3] > 10.0, cop_true[:, :2], np.nan)
        for row, name in enumerate("xy"):
            ax = axes[row, col]
            _line(ax, t, foot_signal(log, "cop_ref", foot), row, color="tab:purple", ls="--", label="reference")
            _line(ax, t, foot_signal(log, "cop_cmd", foot), row, color="tab:purple", lw=0.8, alpha=0.6, label="control")
            _line(ax, t, foot_signal(log, "cop_meas", foot), row, color="tab:purple", lw=1.4, label="measured")
            _line(ax, t, cop_true, row, color="0.3", lw=0.7, ls=":", label="true")
            ax.set_ylabel(f"{foot} CoP {name} (m)")
            ax.grid(alpha=0.3)
            if row == 0 and col == 0:
                ax.legend(fontsize=7, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle("Centre of pressure of each foot" + (f" — {title}" if title else ""))
    fig.tight_layout()
    paths.append(_save(fig, out / "fig8_cop.png"))
    return paths


def _base_q(pos, R, joints):
    import pinocchio as pin

    quat = pin.Quaternion(np.asarray(R, float))
    quat.normalize()
    return np.concatenate([pos, quat.coeffs(), joints])  # coeffs = (x, y, z, w)


def plot_snapshots(log: dict, out_dir, n: int = 6, title: str = "", terrain=None, model=None) -> Path | None:
    """Stick-figure snapshots (side x-z and front y-z views) at ``n`` evenly spaced ticks.

    Needs ``truth.q`` (T, 34), ``truth.pelvis_pos`` (T, 3), ``truth.pelvis_R`` (T, 3, 3);
    returns None (nothing drawn) when they are absent. ``terrain``: an object with
    ``height(x, y)`` to draw the ground under each foot line.
    """
    q = _get(log, "truth.q")
    pos = _get(log, "truth.pelvis_pos")
    R = _get(log, "truth.pelvis_R")
    if q is None or pos is None or R is None:
        return None
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    import pinocchio as pin

    from walking_control.robot_model import build_pinocchio_model

    model = model or build_pinocchio_model()
    data = model.createData()
    t = _time(log)
    n = max(1, min(n, len(q)))
    ticks = np.linspace(0, len(q) - 1, n).round().astype(int)
    sole_ids = [model.getFrameId(f) for f in ("r_sole", "l_sole")]
    # A filmstrip: one axes per view, snapshot j drawn shifted by j * gap along the
    # horizontal axis (the shift is removed from the tick labels' meaning: each
    # snapshot is labelled with its time and its true pelvis position).
    gap = 0.7
    fig, axes = plt.subplots(2, 1, figsize=(max(8.0, 1.6 * n), 7.5))
    colors = {"R_": "tab:red", "L_": "tab:blue"}
    seg_color = [colors.get(model.names[i][:2], "k") for i in range(len(model.joints))]
    for j, k in enumerate(ticks):
        qk = _base_q(pos[k], R[k], q[k])
        pin.framesForwardKinematics(model, data, qk)
        pts = np.array([data.oMi[i].translation for i in range(len(model.joints))])
        soles = [data.oMf[i] for i in sole_ids]
        for h, ax in enumerate(axes):
            shift = j * gap - (pts[1, h] if h == 0 else 0.0)  # side view: follow the pelvis
            for i in range(2, len(model.joints)):
                p = model.parents[i]
                if p == 0:
                    continue
                ax.plot([pts[p, h] + shift, pts[i, h] + shift], [pts[p, 2], pts[i, 2]], "-", color=seg_color[i], lw=1.4)
            for sf, color in zip(soles, ("tab:red", "tab:blue")):
                half = np.array([0.112, 0.0, 0.0]) if h == 0 else np.array([0.0, 0.065, 0.0])
                a, b = sf.act(-half), sf.act(half)
                ax.plot([a[h] + shift, b[h] + shift], [a[2], b[2]], "-", color=color, lw=3)
            if terrain is not None:
                c = pts[1]
                xs = np.linspace(c[h] - 0.3, c[h] + 0.3, 200)
                for sf in soles:
                    if h == 0:
                        z = terrain.height(xs, np.full_like(xs, sf.translation[1]))
                    else:
                        z = terrain.height(np.full_like(xs, sf.translation[0]), xs)
                    ax.plot(xs + shift, z, color="0.5", lw=0.7)
            label = f"t = {t[k]:.1f} s" + (f"\npelvis x = {pts[1, 0]:.3f} m" if h == 0 else "")
            ax.text(j * gap, 1.45, label, ha="center", va="top", fontsize=8)
    for ax, view in zip(
        axes, ("side view (x shifted per snapshot, centred on the pelvis)", "front view (y, shifted per snapshot)")
    ):
        ax.set_aspect("equal")
        ax.set_ylim(-0.05, 1.55)
        ax.set_xlim(-0.4, (n - 1) * gap + 0.4)
        ax.set_xticks([])
        ax.set_ylabel("z (m)")
        ax.set_title(view, fontsize=9)
        ax.grid(alpha=0.2)
    fig.suptitle("Snapshots" + (f" — {title}" if title else ""))
    fig.tight_layout()
    return _save(fig, Path(out_dir) / "snapshots.png")


def plot_stabilizer(log: dict, out_dir, title: str = "") -> Path | None:
    """Write ``stabilizer.png`` (see module docstring); None if the log lacks its signals."""
    need = ("ctrl.com_meas", "truth.com", "ctrl.anchor_right", "ctrl.adm_rate_right", "ctrl.tp_est")
    if not all(k in log for k in need):
        return None
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    t = _time(log)
    n = len(t)
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    err = np.linalg.norm(
        np.asarray(log["ctrl.com_meas"], float)[:n, :2] - np.asarray(log["truth.com"], float)[:n, :2], axis=1
    )
    ax = axes[0]
    ax.plot(t, 100 * err, color="tab:red", lw=1.0, label="|COM estimate − true| (horizontal)")
    td = np.asarray(log.get("ctrl.touchdown", np.zeros(n)), float)[:n]
    for k in np.flatnonzero(td):
        ax.axvline(t[k], color="tab:blue" if td[k] == 1 else "tab:green", lw=0.8, alpha=0.6)
    ax.set_ylabel("observer error [cm]")
    ax.legend(fontsize=8, loc="upper left", title="touchdowns: blue right, green left", title_fontsize=8)
    ax = axes[1]
    for foot, color in (("right", "tab:blue"), ("left", "tab:green")):
        a = np.asarray(log[f"ctrl.anchor_{foot}"], float)[:n, :2]
        p = np.asarray(log[f"truth.{foot}.sole_pos"], float)[:n, :2]
        loaded = np.asarray(log[f"truth.{foot}.force"], float)[:n, 2] > 25.0
        e = np.where(loaded, 1000 * np.linalg.norm(a - p, axis=1), np.nan)
        ax.plot(t, e, color=color, lw=1.0, label=f"{foot} anchor − true sole (loaded)")
    ax.set_ylabel("anchor error [mm]")
    ax.legend(fontsize=8, loc="upper left")
    ax = axes[2]
    for foot, color in (("right", "tab:blue"), ("left", "tab:green")):
        rate = np.asarray(log[f"ctrl.adm_rate_{foot}"], float)[:n]
        ax.plot(t, rate[:, 4], color=color, lw=0.8, label=f"{foot} pitch rate θ̇_y")
        clamp = np.asarray(log.get(f"ctrl.adm_clamp_{foot}", np.zeros(n)), float)[:n].astype(np.int64)
        bound = (clamp & ((1 << 3) | (1 << 4))) != 0
        ax.plot(t[bound], rate[bound, 4], ".", color="black", ms=2.5)
    mode = np.asarray(log.get("ctrl.mode_code", np.zeros(n)), float)[:n]
    if np.any(mode > 0):
        ax2 = ax.twinx()
        ax2.step(t, mode, where="post", color="tab:orange", lw=1.0)
        ax2.set_yticks([0, 1, 2], ["nominal", "degraded", "safe stop"], fontsize=7)
    ax.set_ylabel("admittance rate [rad/s]")
    ax.legend(fontsize=8, loc="upper left", title="black: the tilt-rate clamp bound", title_fontsize=8)
    ax = axes[3]
    ax.plot(t, np.asarray(log["ctrl.tp_est"], float)[:n], color="tab:purple", lw=1.2, label="online T_p estimate")
    ax.set_ylabel("T_p [s]")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8, loc="upper left")
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.suptitle(f"Stabilizer: estimation, anchors, admittance, T_p — {title}" if title else "Stabilizer")
    fig.tight_layout()
    return _save(fig, Path(out_dir) / "stabilizer.png")


def plot_run(log: dict, out_dir, title: str = "", terrain=None) -> list[Path]:
    """All figures of a run (Fig. 8 PNGs, snapshots, stabilizer) into ``out_dir``."""
    paths = plot_fig8(log, out_dir, title=title)
    snap = plot_snapshots(log, out_dir, title=title, terrain=terrain)
    if snap is not None:
        paths.append(snap)
    stab = plot_stabilizer(log, out_dir, title=title)
    if stab is not None:
        paths.append(stab)
    return paths
