"""A standalone test rig: one flexible sole (either kind) under a rigid block."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from cosim.ffrf_sole.config import GRAVITY, FFRFSoleConfig
from cosim.ffrf_sole.jacobian import ContactSwapJacobian
from cosim.ffrf_sole.kinematics import ep_rotation
from cosim.ffrf_sole.modes import SoleModes

#: the sole kinds, by their ``--sole`` name
SOLE_CLASSES = ("ffrf", "modal")
#: how the Newton Jacobian is formed: "swap" (cosim.ffrf_sole.jacobian: the contact's
#: share swapped on a contact-set change) or "exudyn" (Exudyn's own, recomputed)
JACOBIAN_MODES = ("swap", "exudyn")


def sole_class(kind: str):
    """The sole class of ``kind`` ("ffrf": exact FFRF body, "modal": rigid body +
    linear modal coordinates)."""
    if kind == "ffrf":
        from cosim.ffrf_sole.body import FFRFSole

        return FFRFSole
    if kind == "modal":
        from cosim.ffrf_sole.modal import ModalSole

        return ModalSole
    raise ValueError(f"flexible sole kind {kind!r} is unknown; allowed: {', '.join(SOLE_CLASSES)}")


@dataclass
class RigResult:
    """Outcome of :meth:`SoleRig.run` (SI units; world axes).

    Attributes:
        t: (k,) sample times, s; frame: (k, 6) sole-frame pose offset from its
            unloaded rest pose [p − p0, rotation vector], m / rad;
        force: (k, 3) total ground force on the sole, N; cop: (k, 2) CoP in the
            ground plane, m; max_penetration: (k,) deepest bottom-node penetration, m;
        n_active, n_slipping: (k,) patches in contact / slipping;
        load: (6,) external wrench on the block [F, τ] besides gravity;
        expected_fz: the vertical force the ground must carry in equilibrium, N;
        wall_time_s: simulation wall time; sim_time_s: simulated time; rtf; steps;
        n_modes, n_patches; kind: "ffrf" or "modal"; newton_iterations,
        jacobian_updates: Exudyn's counts over the run; set_changes: steps whose
        contact set changed.
    """

    t: np.ndarray
    frame: np.ndarray
    force: np.ndarray
    cop: np.ndarray
    max_penetration: np.ndarray
    n_active: np.ndarray
    n_slipping: np.ndarray
    load: np.ndarray
    expected_fz: float
    wall_time_s: float
    sim_time_s: float
    steps: int
    n_modes: int
    n_patches: int
    kind: str = "ffrf"
    newton_iterations: int = 0
    jacobian_updates: int = 0
    set_changes: int = 0

    @property
    def rtf(self) -> float:
        return self.sim_time_s / self.wall_time_s

    def final(self, window: float = 0.1) -> dict:
        """Means over the last ``window`` s."""
        sel = self.t >= self.t[-1] - window
        return {
            "frame": self.frame[sel].mean(axis=0),
            "force": self.force[sel].mean(axis=0),
            "cop": self.cop[sel].mean(axis=0),
        }


class SoleRig:
    """Standalone rig: one flexible sole (``kind`` "ffrf" or "modal") on a terrain
    under a rigid block (the foot) of mass ``block_mass`` (default F_z0 / g, so the
    block weighs M g / 2 with M = 39 kg) joined rigidly to the sole frame; an optional constant external wrench ``load`` =
    [F, τ] (N, N·m, world axes, moment about the sole-frame origin at rest) on the
    block, ramped in over ``ramp`` s.

    The unloaded sole starts just touching the terrain (as in ``sole_fem.contact``).
    The solver settings below are class attributes (set them on an instance to change
    them for its run).
    """

    spectral_radius: float = 0.8
    modified_newton: bool = True
    newton_tol: float = 1e-8
    verbose: int = 0
    show_timers: bool = False

    def __init__(
        self,
        cfg: FFRFSoleConfig | None = None,
        modes: SoleModes | None = None,
        ground=None,
        block_mass: float | None = None,
        load=None,
        ramp: float = 0.2,
        vtk_dir=None,
        vtk_every: int = 0,
        kind: str = "ffrf",
        jacobian: str = "swap",
    ):
        self.cfg = cfg or FFRFSoleConfig()
        self.sole = sole_class(kind)(self.cfg, modes=modes, ground=ground, name="rig_sole")
        self.kind = kind
        if jacobian not in JACOBIAN_MODES:
            raise ValueError(f"jacobian {jacobian!r} is unknown; allowed: {', '.join(JACOBIAN_MODES)}")
        self.jacobian = jacobian
        self.block_mass = 39.0 / 2 if block_mass is None else float(block_mass)
        if not math.isfinite(self.block_mass) or self.block_mass <= 0:
            raise ValueError(f"block_mass must be > 0 kg, got {block_mass!r}")
        self.load = np.zeros(6) if load is None else np.asarray(load, float)
        if self.load.shape != (6,) or not np.all(np.isfinite(self.load)):
            raise ValueError("load must be 6 finite numbers [Fx, Fy, Fz, tx, ty, tz] (N, N m)")
        if not (ramp > 0):
            raise ValueError(f"ramp must be > 0 s, got {ramp!r}")
        self.ramp = float(ramp)
        if isinstance(vtk_every, bool) or not isinstance(vtk_every, (int, np.integer)) or vtk_every < 0:
            raise ValueError(f"vtk_every must be an integer ≥ 0 (steps), got {vtk_every!r}")
        self.vtk_dir, self.vtk_every = vtk_dir, int(vtk_every)

    def run(self, t_end: float = 1.0, h: float = 1e-3, sample_every: int = 10, progress: bool = False) -> RigResult:
        import time

        import exudyn as exu
        import exudyn.itemInterface as eii
        from exudyn.utilities import InertiaCuboid

        if not (t_end > 0 and h > 0 and t_end >= h):
            raise ValueError(f"need t_end ≥ h > 0 (s), got t_end={t_end!r}, h={h!r}")
        cfg, sole = self.cfg, self.sole
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        Hs = cfg.thickness
        xb = sole.modes.nodes[sole.modes.bottom]
        gh = (
            sole.ground.height_normal(xb[:, 0], xb[:, 1])[0]
            if hasattr(sole.ground, "height_normal")
            else sole.ground.height(xb[:, 0], xb[:, 1])
        )
        hmax = float(np.max(gh))
        p0 = np.array([0.0, 0.0, hmax + Hs])
        g = [0.0, 0.0, -GRAVITY]
        m_sole = sole.add_to(mbs, p0, gravity=g)
        hb = 0.093
        side = [cfg.length, cfg.width, hb]
        inertia = InertiaCuboid(self.block_mass / (side[0] * side[1] * side[2]), side)
        pc = p0 + [0.0, 0.0, hb / 2]
        body = mbs.CreateRigidBody(inertia=inertia, referencePosition=list(pc), gravity=g)
        m_block_bottom = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=[0, 0, -hb / 2]))
        sole.attach(mbs, m_block_bottom)
        del m_sole
        ramp, load = self.ramp, self.load

        def ramp_of(t):
            s = min(max(t / ramp, 0.0), 1.0)
            return s * s * (3 - 2 * s)

        # force and moment about the sole origin ↦ force at the block bottom marker
        mbs.AddLoad(
            eii.LoadForceVector(
                markerNumber=m_block_bottom,
                loadVector=[0, 0, 0],
                loadVectorUserFunction=lambda mbs_, t, l: list(ramp_of(t) * load[:3]),
            )
        )
        mbs.AddLoad(
            eii.LoadTorqueVector(
                markerNumber=m_block_bottom,
                loadVector=[0, 0, 0],
                loadVectorUserFunction=lambda mbs_, t, l: list(ramp_of(t) * load[3:]),
            )
        )
        mbs.Assemble()
        swap = ContactSwapJacobian(mbs, [sole], cfg.contact_damping) if self.jacobian == "swap" else None
        self.swap = swap
        steps = int(round(t_end / h))
        rec: dict[str, list] = {k: [] for k in ("t", "frame", "force", "cop", "pen", "act", "slip")}
        counter = {"k": 0}
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=steps, desc=f"{self.kind} rig", unit="step")

        def pre_step(mbs_, t):
            k = counter["k"]
            st = sole.pre_step(mbs_, h)
            if sole.set_changed and swap is not None:
                swap.contact_changed = True
                mbs_.solverSignalJacobianUpdate = True
            if k % sample_every == 0:
                q, _ = sole.coordinates(mbs_)
                from scipy.spatial.transform import Rotation

                rv = Rotation.from_matrix(ep_rotation(q[3:7] / np.linalg.norm(q[3:7]))).as_rotvec()
                F = st.force.sum(axis=0)
                cop = (st.force[:, 2] @ st.x[:, :2]) / max(F[2], 1e-12)
                rec["t"].append(t)
                rec["frame"].append(np.concatenate([q[:3] - p0, rv]))
                rec["force"].append(F)
                rec["cop"].append(cop)
                rec["pen"].append(float(np.max(sole.bottom_penetration(mbs_))))
                rec["act"].append(int(st.active.sum()))
                rec["slip"].append(int(st.slipping.sum()))
            if self.vtk_every and self.vtk_dir and k % self.vtk_every == 0:
                sole.write_vtk(os.path.join(os.fspath(self.vtk_dir), f"sole_{k:06d}.vtu"), mbs_)
            counter["k"] = k + 1
            if bar is not None:
                bar.update(1)
            return True

        mbs.SetPreStepUserFunction(pre_step)
        ss = exu.SimulationSettings()
        ss.timeIntegration.numberOfSteps = steps
        ss.timeIntegration.endTime = steps * h
        ss.timeIntegration.generalizedAlpha.spectralRadius = float(self.spectral_radius)
        ss.timeIntegration.newton.useModifiedNewton = bool(self.modified_newton)
        ss.timeIntegration.newton.relativeTolerance = float(self.newton_tol)
        ss.timeIntegration.verboseMode = int(self.verbose)
        ss.solution.file.write = False
        ss.show.computationTime = bool(self.show_timers)
        ss.show.statistics = bool(self.show_timers)
        t0 = time.perf_counter()
        solver = exu.MainSolverImplicitSecondOrder()
        if swap is not None:
            solver.SetUserFunctionComputeNewtonJacobian(mbs, swap)
        ok = solver.SolveSystem(mbs, ss)
        wall = time.perf_counter() - t0
        if bar is not None:
            bar.close()
        if not ok:
            raise RuntimeError(f"the {self.kind} sole rig did not converge")
        expected = self.block_mass * GRAVITY + sole.mass * GRAVITY - float(self.load[2])
        self.mbs, self.SC = mbs, SC
        return RigResult(
            t=np.array(rec["t"]),
            frame=np.array(rec["frame"]),
            force=np.array(rec["force"]),
            cop=np.array(rec["cop"]),
            max_penetration=np.array(rec["pen"]),
            n_active=np.array(rec["act"]),
            n_slipping=np.array(rec["slip"]),
            load=self.load.copy(),
            expected_fz=expected,
            wall_time_s=wall,
            sim_time_s=steps * h,
            steps=steps,
            n_modes=sole.modes.n_modes,
            n_patches=sole.modes.n_patches,
            kind=self.kind,
            newton_iterations=int(solver.it.newtonStepsCount),
            jacobian_updates=int(solver.it.newtonJacobiCount),
            set_changes=sole.n_set_changes,
        )
