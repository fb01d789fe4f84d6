"""How large are the FFRF terms the modal sole drops? Measured along a walk.

:class:`InertiaProbe` holds, in one Exudyn system without gravity or contact, an
exact FFRF body (``ObjectFFRFreducedOrder``, :mod:`cosim.ffrf_sole.body`) and a modal
sole (:mod:`cosim.ffrf_sole.modal`) of the same mode basis. Set to the same state
(q, q̇, q̈) = ([p, e, η], rates, accelerations), each one's equations of motion
give a residual ``r = M(q) q̈ − f(q, q̇)`` (Exudyn's own mass matrix and right-hand
side: elastic and damping forces, quadratic velocity terms); their difference is
exactly what the modal model leaves out of the FFRF equations: the frame–mode
inertial coupling, the quadratic velocity terms and the deformation dependence of
the frame's inertia (the elastic and damping terms are the same and cancel).

:func:`measure_walk` walks a scenario on the modal sole, takes each sole's state and
accelerations after every control tick, and compares, per foot and tick:

- on the modes: |d_η| (the dropped modal forces) with |Ω² η| (the elastic forces);
- on the frame: the dropped force |d_p| (N) and moment |d_τ| (N m) with the ground's
  force on that foot.

Gravity's moment on the deformed foam (the η-dependence of the first moment, an
m g |u| ≈ 1.1 N × 0.5 mm term) is left out of the probe; the modal sole keeps
gravity on the frame and on the modes (Ψᵀ Rᵀ g).

Command line: ``python -m cosim.ffrf_sole.dropped_terms [--scenario paper_flat]
[--out DIR]`` writes ``modal_dropped_terms.json`` and ``.png``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from cosim.ffrf_sole.kinematics import ep_glocal, ep_rotation

#: a foot carrying less than this (N) has no elastic load to compare with
MIN_FZ = 20.0


class InertiaProbe:
    """An FFRF body and a modal sole of the same ``modes`` in one Exudyn system
    (see the module docstring); :meth:`dropped` gives the FFRF residual minus the
    modal one at a state."""

    def __init__(self, modes, cfg):
        import exudyn as exu

        from cosim.ffrf_sole.body import FFRFSole
        from cosim.ffrf_sole.modal import ModalSole

        self.SC = exu.SystemContainer()
        mbs = self.SC.AddSystem()
        zero = (0.0, 0.0, 0.0)
        self.ffrf = FFRFSole(cfg, modes=modes, name="probe_ffrf")
        self.ffrf.add_to(mbs, zero, gravity=zero)
        self.modal = ModalSole(cfg, modes=modes, name="probe_modal")
        self.modal.add_to(mbs, zero, gravity=zero)
        mbs.Assemble()
        ss = exu.SimulationSettings()
        ss.solution.file.write = False
        ss.timeIntegration.numberOfSteps = 1
        ss.timeIntegration.endTime = 1e-3
        self.solver = exu.MainSolverImplicitSecondOrder()
        self.solver.InitializeSolver(mbs, ss)
        self.mbs = mbs
        self.m = modes.n_modes
        self.idx = {}
        for key, sole in (("ffrf", self.ffrf), ("modal", self.modal)):
            i_r, i_m = mbs.GetNodeODE2Index(sole.node_rigid), mbs.GetNodeODE2Index(sole.node_modal)
            self.idx[key] = np.r_[np.arange(i_r, i_r + 7), np.arange(i_m, i_m + self.m)]
        self.n = len(np.asarray(mbs.systemData.GetODE2Coordinates()))
        self.q_ref = self.ffrf.q_ref

    def residuals(self, q, q_t, q_tt) -> tuple:
        """(r_ffrf, r_modal): M(q) q̈ − f(q, q̇) of each model at the absolute state
        q = [p, e, η] with rates q_t and accelerations q_tt."""
        import exudyn as exu

        x = np.zeros(self.n)
        v = np.zeros(self.n)
        a = np.zeros(self.n)
        for idx in self.idx.values():
            x[idx] = np.asarray(q, float) - self.q_ref
            v[idx] = q_t
            a[idx] = q_tt
        sd = self.mbs.systemData
        cur = exu.ConfigurationType.Current
        sd.SetODE2Coordinates(x.tolist(), configuration=cur)
        sd.SetODE2Coordinates_t(v.tolist(), configuration=cur)
        sd.SetODE2Coordinates_tt(a.tolist(), configuration=cur)
        self.solver.ComputeMassMatrix(self.mbs)
        M = np.asarray(self.solver.GetSystemMassMatrix())
        self.solver.ComputeODE2RHS(self.mbs)
        rhs = np.asarray(self.solver.GetSystemResidual())[: self.n]
        r = M[: self.n, : self.n] @ a - rhs
        return r[self.idx["ffrf"]], r[self.idx["modal"]]

    def dropped(self, q, q_t, q_tt) -> dict:
        """The dropped terms at one state: ``modal`` (m,) generalized forces on η,
        ``force`` (3,) N and ``moment`` (3,) N m on the frame (world axes), and the
        elastic modal forces ``elastic`` = Ω² η (m,)."""
        rf, rm = self.residuals(q, q_t, q_tt)
        d = rf - rm
        e = np.asarray(q[3:7], float)
        tau_local = 0.25 * ep_glocal(e) @ d[3:7]  # G ė = ω: the EP constraint direction drops out
        return {
            "modal": d[7:],
            "force": d[:3],
            "moment": ep_rotation(e) @ tau_local,
            "elastic": np.asarray(self.ffrf.modes.omega2) * np.asarray(q[7:], float),
        }


def measure_walk(
    scenario: str = "paper_flat", max_time: float | None = None, seed: int = 0, progress: bool = True
) -> dict:
    """Walk ``scenario`` (closed loop) on the modal sole and measure the dropped terms
    after every tick (see the module docstring). Returns the per-tick series and a
    summary (``summary``: per foot, over the ticks the foot carries > MIN_FZ)."""
    from dataclasses import replace

    from cosim.loop import run_scenario
    from cosim.scenario import load_scenario

    sc = load_scenario(scenario)
    if max_time is not None:
        sc = replace(sc, max_time=float(max_time))
    rows: dict[str, list] = {"t": [], "right": [], "left": []}
    probe = {}

    def on_tick(sim, k):
        if "p" not in probe:
            cfg, modes = sim.ffrf
            probe["p"] = InertiaProbe(modes, cfg)
        p = probe["p"]
        rows["t"].append(sim.t)
        for foot, sole in zip(("right", "left"), sim.ffrf_soles):
            q, q_t = sole.coordinates(sim.mbs)
            d = p.dropped(q, q_t, sole.accelerations(sim.mbs))
            F = sole.contact_state(sim.mbs).force.sum(axis=0)
            rows[foot].append(
                [
                    np.linalg.norm(d["modal"]),
                    np.linalg.norm(d["elastic"]),
                    np.linalg.norm(d["force"]),
                    np.linalg.norm(d["moment"]),
                    float(F[2]),
                    float(np.linalg.norm(F)),
                ]
            )

    res = run_scenario(sc, sole="modal", seed=seed, progress=progress, plots=False, on_tick=on_tick)
    out = {
        "scenario": sc.name,
        "sole": "modal",
        "seed": seed,
        "sim_time_s": res.summary()["sim_time_s"],
        "walk_success": bool(res.metrics.success),
        "min_fz_N": MIN_FZ,
        "t": np.asarray(rows["t"]),
        "summary": {},
    }
    for foot in ("right", "left"):
        a = np.asarray(rows[foot])
        out[foot] = a
        loaded = a[:, 4] > MIN_FZ
        ratio = a[loaded, 0] / np.maximum(a[loaded, 1], 1e-12)
        out["summary"][foot] = {
            "loaded_ticks": int(loaded.sum()),
            "ticks": int(len(a)),
            "modal_dropped_over_elastic_rms": float(np.sqrt(np.mean(ratio**2))),
            "modal_dropped_over_elastic_max": float(ratio.max()),
            "modal_dropped_rms": float(np.sqrt(np.mean(a[loaded, 0] ** 2))),
            "modal_elastic_rms": float(np.sqrt(np.mean(a[loaded, 1] ** 2))),
            "modal_dropped_max_all_ticks": float(a[:, 0].max()),
            "frame_force_dropped_max_N": float(a[:, 2].max()),
            "frame_moment_dropped_max_Nm": float(a[:, 3].max()),
            "frame_force_dropped_over_contact_max": float(np.max(a[loaded, 2] / a[loaded, 5])),
            "contact_force_max_N": float(a[:, 5].max()),
        }
    return out


def write_results(out: dict, out_dir, command: str = "") -> tuple:
    """``modal_dropped_terms.json`` (summary, command) and ``.png`` (per foot: the
    dropped and the elastic modal force over time) in ``out_dir``, atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure, write_text

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    keep = {k: out[k] for k in ("scenario", "sole", "seed", "sim_time_s", "walk_success", "min_fz_N", "summary")}
    keep["command"] = command
    js = out_dir / "modal_dropped_terms.json"
    write_text(js, json.dumps(keep, indent=2) + "\n")
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for a, foot in zip(ax, ("right", "left")):
        d = out[foot]
        a.semilogy(out["t"], np.maximum(d[:, 1], 1e-9), label="elastic |Ω² η|")
        a.semilogy(out["t"], np.maximum(d[:, 0], 1e-9), label="dropped FFRF inertial |d_η|")
        a.set_ylabel(f"{foot}: modal force")
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    ax[-1].set_xlabel("time (s)")
    fig.suptitle(f"{out['scenario']}: FFRF terms the modal sole drops, against its elastic forces")
    fig.tight_layout()
    png = save_figure(fig, out_dir / "modal_dropped_terms.png", dpi=110)
    return js, png


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(
        prog="python -m cosim.ffrf_sole.dropped_terms",
        description="Measure the FFRF terms the modal sole drops along a walk.",
    )
    ap.add_argument("--scenario", default="paper_flat")
    ap.add_argument("--max-time", type=float, default=None, help="cap on the simulated time, s")
    ap.add_argument("--out", default="out/modal_dropped_terms")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    out = measure_walk(args.scenario, args.max_time, progress=not args.no_progress)
    cmd = "python -m cosim.ffrf_sole.dropped_terms " + " ".join(argv if argv is not None else sys.argv[1:])
    js, png = write_results(out, args.out, cmd.strip())
    for foot, s in out["summary"].items():
        print(
            f"{foot}: dropped/elastic modal force rms {s['modal_dropped_over_elastic_rms']:.2e}, max "
            f"{s['modal_dropped_over_elastic_max']:.2e} over {s['loaded_ticks']} loaded ticks; frame "
            f"force up to {s['frame_force_dropped_max_N']:.3f} N, moment up to "
            f"{s['frame_moment_dropped_max_Nm']:.4f} N m"
        )
    print(f"wrote {js} and {png}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
