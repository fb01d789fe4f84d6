"""Co-simulation speed: real-time factor per sole kind and terrain, standing and
with moving servo targets, where the time goes, the bed sole's contact evaluation per
step (one sample per patch, as first built, against the default sub-patch
quadrature), and the step-size check.

Plain script (``make bench`` runs it); prints its figures. About a minute.
RTF = simulated time / wall time, for the same per-tick work as ``cosim.loop``
(read_sensors + ground_truth + advance every 5 ms; no controller).
"""

from __future__ import annotations

import cProfile
import io
import os
import pstats
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from cosim.simulation import Simulation  # noqa: E402
from cosim.step_convergence import walk_contacts  # noqa: E402
from sole_fem.ground import GravelGround  # noqa: E402
from walking_control.robot_model import half_sitting_joints  # noqa: E402
from walking_control.robot_table import JOINT_NAMES  # noqa: E402

DT = 0.005
Q0 = half_sitting_joints()
IDX = {n: i for i, n in enumerate(JOINT_NAMES)}


def moving_targets(t: float) -> np.ndarray:
    """A 0.8 Hz squat (hips, knees, ankles ±0.08/0.16 rad) with a chest sway and an
    arm swing, faded in over the first 0.5 s (a smooth start: the stiff, well-damped
    servos track a commanded velocity step within ~30 ms and would make the robot hop)."""
    q = Q0.copy()
    fade = 0.5 * (1 - np.cos(np.pi * min(t / 0.5, 1.0)))
    s = fade * 0.08 * np.sin(2 * np.pi * 0.8 * t)
    for side in "RL":
        q[IDX[f"{side}_HIP_P"]] -= s
        q[IDX[f"{side}_KNEE_P"]] += 2 * s
        q[IDX[f"{side}_ANKLE_P"]] -= s
        q[IDX[f"{side}_SHOULDER_P"]] += fade * 0.3 * np.sin(2 * np.pi * 0.5 * t)
    q[IDX["CHEST_P"]] += fade * 0.05 * np.sin(2 * np.pi * 0.3 * t)
    return q


def run(sim: Simulation, seconds: float, moving: bool) -> dict:
    it = sim.solver.it
    n0, j0 = it.newtonStepsCount, it.newtonJacobiCount
    st0 = dict(sim.stats)
    split = {"sensors+truth": 0.0, "advance": 0.0}
    w0 = time.perf_counter()
    n = int(round(seconds / DT))
    for _k in range(n):
        c0 = time.perf_counter()
        sim.read_sensors()
        sim.ground_truth()
        c1 = time.perf_counter()
        sim.advance(moving_targets(sim.t + DT) if moving else Q0, DT)
        split["sensors+truth"] += c1 - c0
        split["advance"] += time.perf_counter() - c1
    wall = time.perf_counter() - w0
    steps = sim.stats["steps"] - st0["steps"]
    pre = sim.stats["pre_step_s"] - st0["pre_step_s"]
    return {
        "rtf": seconds / wall,
        "wall": wall,
        "steps": steps,
        "newton_per_step": (it.newtonStepsCount - n0) / max(steps, 1),
        "jacobians": it.newtonJacobiCount - j0,
        "pre_step_us": pre / max(steps, 1) * 1e6,
        "python_pre_step_s": pre,
        "exudyn_s": split["advance"] - pre,
        "sensors_truth_s": split["sensors+truth"],
    }


def contact_cost() -> None:
    """One contact evaluation of both feet (update + tangent, as the pre-step does),
    bed sole, each foot at the nominal load on gravel and on flat ground: CPU time per
    call, best of 15 x 400 calls."""
    from cosim.point_contact import PointSoleContact
    from cosim.soles import BED_SUBDIVISIONS, bed_sole
    from cosim.terrain import as_height_field
    from cosim.zyx_angles import rotation_zyx

    fz0 = 39.0 * 9.81 / 2
    g = GravelGround(seed=0)
    R = np.stack([rotation_zyx(0, 0.005, 0), rotation_zyx(0, 0, -0.004)])
    z = np.zeros((2, 3))
    print(
        "bed-sole contact evaluation per step, both feet at F_z0 (CPU time, best of 15 x 400; "
        "gravel on the default 0.5 mm grid and on the former 1 mm grid):"
    )
    for n in (1, BED_SUBDIVISIONS[0]):
        line = f"  {n} x {n} sub-points per patch:"
        terrains = (
            ("gravel", as_height_field(g)),
            ("gravel on a 1 mm grid", as_height_field(g, resolution=0.001)),
            ("flat", as_height_field("flat")),
        )
        for name, terrain in terrains:
            c = PointSoleContact(bed_sole(n_sub=(n, n)), terrain, n_feet=2)
            p = np.array([[0.0, -0.09, 0.0], [0.02, 0.09, 0.0]])
            for k in range(2):  # the height at which each foot carries F_z0
                lo, hi = g.z - 0.01, g.z + 0.03
                for _ in range(50):
                    p[k, 2] = 0.5 * (lo + hi)
                    c.reset()
                    fz = c.evaluate(R, p, z, z, linearize=False).wrench[k, 2]
                    lo, hi = (p[k, 2], hi) if fz > fz0 else (lo, p[k, 2])
            best = np.inf
            for _ in range(15):
                c0 = time.process_time()
                for _ in range(400):
                    c.evaluate(R, p, z, z, update=True)
                best = min(best, (time.process_time() - c0) / 400)
            line += f" {name} {best * 1e6:6.1f} us"
        print(line + (" (the first version's sampling)" if n == 1 else " (default)"))
    print()


def main() -> None:
    seconds = 2.0
    contact_cost()
    try:
        load = os.getloadavg()[0]
    except OSError:  # pragma: no cover
        load = float("nan")
    print(f"machine: {os.cpu_count()} cores, load average {load:.1f} (timings scale with load)")
    print(f"each case: reset (1.5 s settle, not timed) + {seconds} s timed; 5 ms ticks, h = 1 ms\n")
    gravel = GravelGround(seed=0)
    print(
        f"{'sole':6s} {'terrain':7s} {'motion':8s} {'RTF':>6s} {'Newton/step':>11s} {'Jac':>4s} "
        f"{'pre-step':>9s} {'split python/exudyn/sensors [s]':>32s}"
    )
    for sole in ("bed", "rigid"):
        for terrain_name, terrain in (("flat", "flat"), ("gravel", gravel)):
            sim = Simulation(sole=sole, terrain=terrain)
            sim.reset(Q0)
            for moving in (False, True):
                r = run(sim, seconds, moving)
                print(
                    f"{sole:6s} {terrain_name:7s} {'moving' if moving else 'standing':8s} "
                    f"{r['rtf']:6.2f} {r['newton_per_step']:11.2f} {r['jacobians']:4d} "
                    f"{r['pre_step_us']:7.0f}us "
                    f"{r['python_pre_step_s']:10.2f} / {r['exudyn_s']:5.2f} / "
                    f"{r['sensors_truth_s']:5.2f}"
                )
            sim.close()

    print("\nprofile: bed sole, flat, moving targets, 1 s (cProfile, top by own time;")
    print("the Python pre-step runs in the Exudyn worker thread and is profiled there)")
    sim = Simulation(sole="bed")
    main_prof, step_prof = cProfile.Profile(), cProfile.Profile()
    inner = sim._pre_step

    def profiled_pre_step(mbs, t):
        step_prof.enable()
        try:
            return inner(mbs, t)
        finally:
            step_prof.disable()

    sim._pre_step = profiled_pre_step
    sim.reset(Q0)
    main_prof.enable()
    r = run(sim, 1.0, True)
    main_prof.disable()
    sim.close()
    print(
        f"wall {r['wall']:.2f} s = Exudyn C++ {r['exudyn_s']:.2f} s + Python pre-step "
        f"{r['python_pre_step_s']:.2f} s + sensors/ground truth {r['sensors_truth_s']:.2f} s"
    )
    for title, prof in (
        ("worker thread (pre-step, once per 1 ms step)", step_prof),
        ("main thread (read_sensors, ground_truth, advance)", main_prof),
    ):
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(8)
        lines = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
        start = next(i for i, ln in enumerate(lines) if "ncalls" in ln)
        print(f"-- {title}")
        print("\n".join(lines[start : start + 9]))

    print("\nstep size: bed sole, flat, moving targets from the placement (no settle), 0.6 s;")
    print("differences against h = 0.25 ms")
    out = {}
    for h in (1e-3, 5e-4, 2.5e-4):
        sim = Simulation(sole="bed", step_size=h, settle_time=0.0)
        sim.reset(Q0)
        com, fz = [], []
        for _ in range(int(0.6 / DT)):
            sim.advance(moving_targets(sim.t + DT), DT)
            gt = sim.ground_truth()
            com.append(gt["com"])
            fz.append([gt["right"]["force"][2], gt["left"]["force"][2]])
        sim.close()
        out[h] = (np.array(com), np.array(fz))
    ref = out[2.5e-4]
    for h in (1e-3, 5e-4):
        dcom = np.abs(out[h][0] - ref[0]).max()
        dfz = np.abs(out[h][1] - ref[1]).max()
        print(
            f"h = {h * 1e3:.1f} ms: max |COM - COM_ref| = {dcom * 1e3:.3f} mm, "
            f"max |F_z - F_z,ref| = {dfz:.1f} N (F_z spans {np.ptp(ref[1]):.0f} N)"
        )

    walk_step_size()


def walk_step_size(seconds: float = 6.0) -> None:
    """The F_z and CoP the controller samples, h = 1 / 0.5 ms against 0.25 ms, over
    the first `seconds` of paper_flat (weight shift, right foot's lift-off, swing,
    touchdown)."""
    print(
        f"\nstep size on a walk: paper_flat, closed loop, bed sole, noise-free, first "
        f"{seconds:g} s; per foot RMS of F_z at the 5 ms ticks against h = 0.25 ms (% of the "
        "foot's mean load) and of the CoP where both carry > F_z0/4"
    )
    res = {h: walk_contacts(h, seconds) for h in (1e-3, 5e-4, 2.5e-4)}
    ref = res[2.5e-4][0]
    for h, (a, wall) in res.items():
        line = f"h = {h * 1e3:.2f} ms (RTF {seconds / wall:.2f}):"
        for k, foot in enumerate(("right", "left")):
            fz, fr = a[:, 3 * k], ref[:, 3 * k]
            loaded = (fr > 191.3 / 4) & (fz > 191.3 / 4)
            dc = np.hypot(*(a[loaded, 3 * k + 1 : 3 * k + 3] - ref[loaded, 3 * k + 1 : 3 * k + 3]).T)
            line += (
                f"  {foot}: F_z {100 * np.sqrt(np.mean((fz - fr) ** 2)) / fr.mean():.2f} %, "
                f"max {np.abs(fz - fr).max():.1f} N; CoP {1e3 * np.sqrt(np.mean(dc**2)):.2f} mm"
            )
        print(line)


if __name__ == "__main__":
    main()
