"""Convergence of the flexible sole's gravel contact in the terrain sampling.

Each patch's contact is the integral of its penetration over the patch's area
(:mod:`cosim.ffrf_sole.contact`, the midpoint rule of ``cosim.patch_quadrature``);
the sampling (``FFRFSoleConfig.subsamples``) changes how finely the stones are seen,
not the sole's coordinates (the same modes, the same 84 patches). This study puts the
sole at a fixed orientation and position on a stone bed, pressed down until the
ground carries the nominal load F_z0 = 39 kg · g / 2, solves the modal coordinates'
static equilibrium with the contact, and compares the ground's wrench on the sole
(force, centre of pressure, moment at the sole-frame origin) between the default
sampling and one twice as fine, each at its own height; and it reports the force the
old one-point-per-patch contact carries at the default's pose.

Static problem at a fixed frame pose q_f = [p, e]: find η with
``Ω² η = Q_η(q_f, η)`` (the contact's modal forces; the patches stick where they
touched: anchors at the undeformed contact points), by Newton's method on the
step's linear contact law (its modal stiffness block), with the active set updated
every iteration (on stones that law leaves out the terrain's curvature, so the
iteration converges linearly: a few hundred iterations to a relative step of 1e-7).
The frame height for the load: the secant method.

Command line: ``python -m cosim.ffrf_sole.gravel_convergence [--seeds 0 1 2 3 4]
[--subsamples NX NY] [--out DIR]`` writes ``ffrf_gravel_convergence.json`` and ``.md``
(``--subsamples``: the sampling compared with one twice as fine instead of the sole's
default). A pose whose static problem does not converge is a row that says so, left
out of the worst case.
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from cosim.ffrf_sole.config import GRAVITY, FFRFSoleConfig
from cosim.ffrf_sole.contact import PatchContact
from cosim.ffrf_sole.kinematics import cross_rows
from sole_fem.cli_args import nonneg_int, output_dir

#: the nominal load of one foot, N
LOAD = 39.0 * GRAVITY / 2
#: the poses: (name, roll rad, pitch rad, shift along x m as a fraction of a patch)
POSES = (
    ("level", 0.0, 0.0, 0.0),
    ("pitch 20 mrad", 0.0, 0.02, 0.0),
    ("roll 20 mrad", 0.02, 0.0, 0.0),
    ("shifted half a patch", 0.0, 0.0, 0.5),
)


def _euler(roll: float, pitch: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_euler("xy", [roll, pitch]).as_quat()
    return np.array([w, x, y, z])


def static_wrench(contact: PatchContact, frame, tol: float = 1e-7, max_iter: int = 20000) -> dict:
    """The sole's static equilibrium at the frame pose ``frame`` = [p (3), e (4)]:
    modal coordinates η, the patch forces and the ground's wrench on the sole (force
    N, moment N m at the sole-frame origin, CoP m; world axes)."""
    modes = contact.modes
    m = modes.n_modes
    q = np.concatenate([np.asarray(frame, float), np.zeros(m)])
    qt = np.zeros_like(q)
    w2 = np.asarray(modes.omega2, float)
    contact.anchor = None
    contact.kinematics(q, qt)
    contact.anchor = contact.kinematics(q, qt)[3].copy()  # stick where the undeformed sole touches
    for it in range(max_iter):  # noqa: B007 (it counts the iterations, read after the loop)
        Q0, K, _ = contact.linearize(q, qt, 0.0)
        step = np.linalg.solve(np.diag(w2) + K[7:, 7:], Q0[7:] - w2 * q[7:])
        q[7:] += step
        if np.linalg.norm(step) <= tol * max(float(np.linalg.norm(q[7:])), 1e-30):
            break
    else:
        raise RuntimeError("the static contact solve did not converge")
    contact.linearize(q, qt, 0.0)
    assert contact.frozen is not None  # set by linearize
    st = contact.frozen["start"]
    F = st.force.sum(axis=0)
    tau = cross_rows(st.x - q[:3], st.force).sum(axis=0)
    fn = np.where(st.active, st.fn, 0.0)
    cop = (fn @ st.x) / fn.sum() if fn.sum() > 0 else np.full(3, np.nan)
    return {
        "eta": q[7:].copy(),
        "force": F,
        "moment": tau,
        "cop": cop,
        "iterations": it + 1,
        "active": int(st.active.sum()),
    }


def frame_for_load(contact: PatchContact, xy, e, load: float = LOAD) -> np.ndarray:
    """The frame [p, e] at horizontal position ``xy`` and orientation ``e`` whose
    height makes the ground carry ``load`` (N) in static equilibrium (secant method
    from the unloaded sole just touching the highest point under it)."""
    modes = contact.modes
    from cosim.ffrf_sole.kinematics import ep_rotation

    R = ep_rotation(e)
    X = np.asarray(xy, float).tolist() + [0.0]
    bottom = modes.nodes[modes.bottom] @ R.T + X
    h, _ = contact.height_normal(bottom)
    z_touch = float(np.max(h - bottom[:, 2]))  # lift that makes the highest point just touch

    def fz(z):
        return static_wrench(contact, np.r_[xy, z, e])["force"][2] - load

    z0, z1 = z_touch - 2e-4, z_touch - 4e-4
    f0, f1 = fz(z0), fz(z1)
    for _ in range(40):
        z2 = z1 - f1 * (z1 - z0) / (f1 - f0)
        z0, f0, z1, f1 = z1, f1, z2, fz(z2)
        if abs(f1) < 1e-6 * load:
            return np.r_[xy, z1, e]
    raise RuntimeError("no frame height carries the load")


def study(seeds=(0, 1, 2, 3, 4), poses=POSES, cfg=None, modes=None) -> list[dict]:
    """Per stone bed and pose (see the module docstring): the wrench at nominal load
    with the default sampling and with one twice as fine (each at its own frame
    height), and the force the one-point-per-patch contact carries at the default's
    frame."""
    from cosim.ffrf_sole.modes import build_modes
    from sole_fem.ground import GravelGround

    cfg = cfg or FFRFSoleConfig()
    modes = modes if modes is not None else build_modes(cfg)
    default = tuple(cfg.subsamples)
    fine = tuple(2 * k for k in default)
    pitch_x = cfg.length / cfg.patches[0]
    rows = []
    for seed in seeds:
        ground = GravelGround(seed=int(seed))
        c = {s: PatchContact(modes, replace(cfg, subsamples=s), ground) for s in (default, fine, (1, 1))}
        for name, roll, pitch, shift in poses:
            e = _euler(roll, pitch)
            xy = [shift * pitch_x, 0.0]
            row = {
                "seed": int(seed),
                "pose": name,
                "default": "x".join(map(str, default)),
                "fine": "x".join(map(str, fine)),
            }
            try:
                wrench = {}
                for s in (default, fine):
                    frame = frame_for_load(c[s], xy, e)
                    w = static_wrench(c[s], frame)
                    wrench["x".join(map(str, s))] = {
                        "frame_z_m": float(frame[2]),
                        **{k: np.asarray(w[k]).tolist() for k in ("force", "moment", "cop", "active")},
                    }
                    if s == default:
                        frame_default = frame
            except RuntimeError as err:  # the static iteration or the height search did not converge
                rows.append({**row, "failed": str(err)})
                continue
            try:
                point_fz = float(static_wrench(c[(1, 1)], frame_default)["force"][2])
            except RuntimeError:  # the old contact's own static solve: reported as missing
                point_fz = float("nan")
            rows.append({**row, "wrench": wrench, "point_contact_fz_N": point_fz})
    return rows


def solved(rows) -> list[dict]:
    """The rows whose static problems converged at both samplings."""
    return [r for r in rows if "failed" not in r]


def differences(row: dict) -> dict:
    """The default sampling against the fine one: |ΔF| / |F|, the CoP distance (m),
    |ΔM| / (F_z L / 2) (moment at the sole-frame origin; L the sole's length)."""
    wa, wb = row["wrench"][row["default"]], row["wrench"][row["fine"]]
    Fa, Fb = np.array(wa["force"]), np.array(wb["force"])
    Ma, Mb = np.array(wa["moment"]), np.array(wb["moment"])
    scale = abs(Fb[2]) * 0.224 / 2
    return {
        "force_rel": float(np.linalg.norm(Fa - Fb) / np.linalg.norm(Fb)),
        "cop_m": float(np.linalg.norm(np.array(wa["cop"])[:2] - np.array(wb["cop"])[:2])),
        "moment_rel": float(np.linalg.norm(Ma - Mb) / scale),
    }


def write_results(rows, out_dir, command: str = "") -> tuple:
    from sole_fem.atomic import write_text

    ok = solved(rows)
    if not ok:  # checked before any file is written
        raise RuntimeError("no pose of the study converged: nothing to compare")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    js = out_dir / "ffrf_gravel_convergence.json"
    write_text(
        js,
        json.dumps(
            {
                "command": command,
                "load_N": LOAD,
                "rows": rows,
                "differences": [differences(r) if "failed" not in r else None for r in rows],
            },
            indent=1,
        )
        + "\n",
    )
    d0, f0 = rows[0]["default"], rows[0]["fine"]
    lines = [
        "# Flexible sole on gravel: contact convergence in the terrain sampling",
        "",
        f"Command: `{command}`",
        "",
        f"The sole (12 x 7 patches, 93 modes) on a 10/20 mm stone bed at a fixed orientation and "
        f"position, pressed down until the ground carries F_z0 = {LOAD:.1f} N, the modes' static "
        "equilibrium solved (cosim.ffrf_sole.gravel_convergence), with the default sampling "
        f"({d0} sub-points per patch) and one twice as fine ({f0}), each at its own height: "
        "force (|ΔF| / |F|), CoP (mm), moment at the sole-frame origin (|ΔM| / (F_z L/2)). Last "
        f"column: the force one point per patch (the patch centre) carries at the {d0} sole's pose.",
        "",
        "| bed | pose | patches touching | force | CoP (mm) | moment | 1 point per patch: F_z (N) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if "failed" in r:
            lines.append(f"| {r['seed']} | {r['pose']} | static solve did not converge: {r['failed']} | | | | |")
            continue
        d = differences(r)
        lines.append(
            f"| {r['seed']} | {r['pose']} | {r['wrench'][d0]['active']} | "
            f"{100 * d['force_rel']:.2f} % | {1e3 * d['cop_m']:.2f} | {100 * d['moment_rel']:.2f} % | "
            f"{r['point_contact_fz_N']:.1f} |"
        )
    worst = {k: max(differences(r)[k] for r in ok) for k in ("force_rel", "cop_m", "moment_rel")}
    lines += [
        "",
        f"Worst over the table ({len(ok)} of {len(rows)} poses solved): force {100 * worst['force_rel']:.2f} %, CoP "
        f"{1e3 * worst['cop_m']:.2f} mm, moment {100 * worst['moment_rel']:.2f} %.",
    ]
    md = out_dir / "ffrf_gravel_convergence.md"
    write_text(md, "\n".join(lines) + "\n")
    return js, md


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(
        prog="python -m cosim.ffrf_sole.gravel_convergence",
        description="Convergence of the flexible sole's gravel contact in the sampling.",
    )
    ap.add_argument("--seeds", type=nonneg_int("seed"), nargs="+", default=[0, 1, 2, 3, 4], help="stone beds")
    ap.add_argument("--out", default="out/ffrf_gravel_convergence")
    ap.add_argument(
        "--subsamples",
        type=int,
        nargs=2,
        metavar=("NX", "NY"),
        help="sub-points per patch of the sampling compared with one twice as fine (default: the sole's own, "
        f"{'x'.join(map(str, FFRFSoleConfig().subsamples))})",
    )
    args = ap.parse_args(argv)
    cfg = FFRFSoleConfig()
    if args.subsamples is not None:
        if min(args.subsamples) < 1:
            ap.error(f"--subsamples needs two integers >= 1, got {args.subsamples[0]} {args.subsamples[1]}")
        cfg = replace(cfg, subsamples=tuple(args.subsamples))
    output_dir(ap, args.out)  # before any solve
    rows = study(seeds=args.seeds, cfg=cfg)
    cmd = "python -m cosim.ffrf_sole.gravel_convergence " + " ".join(argv if argv is not None else sys.argv[1:])
    js, md = write_results(rows, args.out, cmd.strip())
    print(Path(md).read_text())
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
