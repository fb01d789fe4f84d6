"""The co-simulated robot: Exudyn physics + soles + terrain + sensors, one class.

This module assembles the model and steps it; the class's other jobs are in
``cosim.sim_kinematics`` (placement, sole-frame kinematics), ``cosim.sim_worker`` (the
Exudyn worker thread), ``cosim.sim_outputs`` (sensor readings, ground truth),
``cosim.sim_flexible`` (the ffrf / modal soles), ``cosim.generalized_contact`` (the
contact in generalized coordinates) and ``cosim.sim_solver`` (Exudyn's time-integration
settings).

``Simulation(sole="bed"|"rigid"|"ffrf"|"modal", terrain="flat"|<sole_fem.ground object>, ...)``;
``reset(q_joints)`` places the robot; then, every control tick,
``read_sensors()`` -> controller -> ``advance(q_cmd, 0.005)``. ``ground_truth()``
is for metrics and logs only — the controller sees nothing but ``SensorReadings``.

Physics
-------
- Robot: ``cosim.exudyn_robot.ExudynRobot`` (kinematic tree, 40 minimal
  coordinates, PD servos in C++ with per-step torque limits).
- Integrator: Exudyn's implicit generalized-α (spectral radius 0.8, modified
  Newton), **step h = 1 ms** by default; why, and the step-size study, in
  ``cosim.sim_solver``.
- Contact formulation: per-point sole contact (``cosim.soles``' points,
  ``cosim.point_contact``'s law) against the terrain
  height field (``cosim.terrain``), over the 2 × 84 (bed; each patch's contact
  integrated over its cell at 5 × 5 sub-points) or 2 × 104 (rigid) points,
  **linearly implicit**: at the start of every step
  (PreStep) the exact nonlinear contact wrench of each foot ``W0`` and its tangent
  stiffness and damping (6×6) are evaluated at the current state and the friction
  anchors are advanced; they are mapped to the 40 generalized coordinates
  (``Q0 = Σ Jᵀ W0``, ``K = Σ Jᵀ K6 J``, ``D = Σ Jᵀ D6 J`` with the sole frames'
  Jacobians ``J``) and handed to an ``ObjectGenericODE2`` on the robot's node, so
  that within the step the contact force ``Q0 - K (q - q0) - D (q̇ - q̇0)`` is
  implicit and its Jacobian exact for the step's contact set. Why: Exudyn's
  ``GeneralContact`` costs ~16 µs per kinematic-tree marker per Newton iteration
  (measured: 2 × 84 markers would be ~3 ms per iteration) and friction on
  position markers hung its solver; a Python force user function is called at every
  Newton iteration and ~80 times per numerical Jacobian. The linearly implicit
  coupling calls Python once per step and keeps the stiff contact stable at 1 ms;
  its error is the change of the contact set within one step (a point that touches
  down mid-step pushes from the next step on: ≤ v h = 0.1 mm at 0.1 m/s).
- Terrain: flat is the exact plane; gravel and plank-to-gravel are
  ``sole_fem.ground`` surfaces sampled on a 0.5 mm grid (``cosim.terrain``).

- ``sole="ffrf"``: each foot carries a ``cosim.ffrf_sole.FFRFSole`` (the FEM foam as
  an ``ObjectFFRFreducedOrder`` body with patch contact on the terrain, one mode basis
  shared by both feet) bonded to the foot's sole frame by a rigid
  ``ObjectJointGeneric`` on a ``MarkerKinematicTreeRigid``; the point-sole contact
  object is not used: PreStep has each sole linearize its patch contact for the step
  (``FFRFSole.pre_step``, the "linearized" scheme). The robot is placed with the
  unloaded foam just touching the terrain. The F/T sensors and ground truth use the
  soles' contact wrenches; ``write_sole_vtk`` writes the deformed meshes. Measured:
  ``paper_flat`` and ``paper_gravel`` walk in closed loop, RTF ~0.04–0.05 (see
  ``cosim.ffrf_sole`` for where the time goes). ``sole="modal"``: the same with
  ``cosim.ffrf_sole.ModalSole`` (rigid body + linear modal coordinates, same modes
  and contact, no FFRF inertial coupling; several times faster). BLAS is held to one thread while the
  FFRF soles run (threadpoolctl). Adaptive steps are not reduced below
  ``FFRF_MIN_STEP``: a run whose Newton fails stops with an error.

Stepping (``cosim.sim_worker``): Exudyn's ``SolveSteps`` recomputes the Newton Jacobian (numerically, ~80
tree evaluations, ~1.4 ms here) at every call; so one call integrates the whole run
in a worker thread and the PreStep function hands control back to the caller at the
end of each ``advance`` (strict hand-over, the two threads never run at once). A
tick lasts ``duration``; only after an adaptive step reduction (Newton failure) can
one tick end half a step later — ``t`` is always the exact simulated time.

Reset: the base is placed so that both soles are level (the posture's foot
orientation, yaw ``base_xy_yaw[2]``), their midpoint at ``base_xy_yaw[:2]``, the
contact points that meet the highest terrain just touching, then lowered by the
sole's static compression under half the weight; then the robot settles for
``settle_time`` (default 1.5 s: the slowest mode, the body swaying on the compliant
ankles and soles at ~1.3 Hz, has decayed by then) with the servos holding ``q_joints``. The clock is
then reset: ``t = 0`` after settling.
"""

from __future__ import annotations

import time

import numpy as np

from cosim.exudyn_robot import GRAVITY, N_JOINTS, ExudynRobot
from cosim.generalized_contact import generalized_contact
from cosim.point_contact import PointSoleContact
from cosim.sensors_sim import SensorNoise, SimulatedSensors
from cosim.servos import ServoGains, ServoTargets
from cosim.sim_flexible import FlexibleSoles, flexible_sole_model
from cosim.sim_kinematics import FOOT_BODIES, SOLE_FRAMES, SimKinematics
from cosim.sim_outputs import FEET, SimOutputs
from cosim.sim_solver import simulation_settings
from cosim.sim_worker import WorkerThread
from cosim.soles import SOLE_BUILDERS, build_sole
from cosim.terrain import as_height_field

__all__ = ["Simulation", "DEFAULT_STEP", "FLEXIBLE_SOLES", "FEET", "SOLE_FRAMES", "FT_FRAMES", "FOOT_BODIES", "GRAVITY"]

DEFAULT_STEP = 1.0e-3  # s
#: the flexible soles (cosim.ffrf_sole): the exact FFRF body and the modal sole
FLEXIBLE_SOLES = ("ffrf", "modal")
#: steps after which a contact swap of the Newton matrix recomputes it in full
SWAP_MAX_AGE = 100
FT_FRAMES = ("r_ankle_ft", "l_ankle_ft")


class Simulation(SimKinematics, SimOutputs, FlexibleSoles, WorkerThread):
    """The simulated HRP-4-class robot on soft (``bed``) or rigid soles.

    Args:
        sole: a key of ``cosim.soles.SOLE_BUILDERS`` ("bed", "rigid"), "ffrf" (the
            FFRF foam body) or "modal" (rigid body + modal coordinates); both on any
            terrain.
        terrain: "flat" or a ``sole_fem.ground`` object (or a ``cosim.terrain``
            height field).
        sole_model: ``sole_fem.model.SoleModel`` for the bed's calibration (default
            ``SoleModel.default()``).
        noise: ``cosim.sensors_sim.SensorNoise`` or None (noise-free sensors).
        seed: seed of the sensor noise.
        step_size: integration step [s] (default 1 ms).
        servo_gains: ``cosim.servos.ServoGains``.
        settle_time: simulated settling after ``reset`` [s].
        encoders: where the joint encoders sit. "link" (default): they read the
            joint angle itself. "motor": before the joint's flexibility (the servo
            stiffness Kp stands for it), so they read the motor position = the
            servo's current position reference and the controller does not see
            the joints' static deflection under load — one source of the static
            COM bias the paper's observer shows.
        ffrf_patches: (px, py) contact patches of the flexible sole (default 12 x 7, at
            18.7 x 18.6 mm no coarser than the gravel's stones; 93 modes). Coarser
            grids are allowed on flat ground only: 8 x 5 (49 modes) is within 5 % of
            the full FEM in compression and tilt and ~3x faster.
        push: a ``cosim.perturbation.PelvisPush`` (world force on the pelvis' centre
            of mass over a time window of the clock ``t``; each step gets the push
            times the fraction of the step it overlaps), or None.
        payload: kg, a point mass at the torso's centre of mass (the servo gains
            stay those of the robot without it).
        sole_stiffness_scale: the simulated foam's modulus over ``sole_model``'s:
            the bed is calibrated to ``scale × K6``, the FFRF foam gets ``scale × E``
            (not for the rigid sole).
    Attributes: ``mass`` [kg], ``joint_names`` (34), ``t`` [s], ``step_size`` [s],
    ``ffrf`` (the flexible soles' ``(FFRFSoleConfig, modes)``, None for bed / rigid).
    """

    def __init__(
        self,
        sole: str = "bed",
        terrain="flat",
        sole_model=None,
        noise: SensorNoise | None = None,
        seed: int = 0,
        step_size: float | None = None,
        servo_gains: ServoGains | None = None,
        settle_time: float = 1.5,
        encoders: str = "link",
        ffrf_patches=None,
        push=None,
        payload: float = 0.0,
        sole_stiffness_scale: float = 1.0,
    ):
        if sole not in SOLE_BUILDERS and sole not in FLEXIBLE_SOLES:
            allowed = ", ".join(sorted(SOLE_BUILDERS) + list(FLEXIBLE_SOLES))
            raise ValueError(f"sole {sole!r} is unknown; allowed: {allowed}")
        h = DEFAULT_STEP if step_size is None else step_size
        if not (isinstance(h, (int, float)) and np.isfinite(h) and 1e-5 <= h <= 5e-3):
            raise ValueError(f"step_size must be a time in [1e-5, 5e-3] s, got {step_size!r}")
        if not (np.isfinite(settle_time) and settle_time >= 0):
            raise ValueError(f"settle_time must be >= 0 s, got {settle_time!r}")
        if encoders not in ("link", "motor"):
            raise ValueError(f"encoders {encoders!r} is unknown; allowed: link, motor")
        self.encoders = encoders
        if sole_model is None and sole == "bed":
            from sole_fem.model import SoleModel

            sole_model = SoleModel.default()
        from cosim.perturbation import check_value, scaled_sole_model

        stiffness_scale = check_value("sole_stiffness_scale", sole_stiffness_scale)
        if stiffness_scale != 1.0 and sole == "rigid":
            raise ValueError("sole_stiffness_scale is for a foam sole (bed, ffrf, modal), not the rigid sole")
        if stiffness_scale != 1.0 and sole == "bed":
            sole_model = scaled_sole_model(sole_model, stiffness_scale)
        self.sole_stiffness_scale = stiffness_scale
        self.push = push
        self.push_impulse_applied = np.zeros(3)  # N·s, world, since reset
        self.sole_kind = sole
        self.sole_model = sole_model
        self.step_size = float(h)
        self.settle_time = float(settle_time)
        self.robot = ExudynRobot(gains=servo_gains, payload=check_value("payload", payload))
        self.terrain = as_height_field(terrain)
        self.ffrf = None
        if sole in FLEXIBLE_SOLES:
            self.ffrf = flexible_sole_model(self.terrain, ffrf_patches, stiffness_scale)
            self.sole = None
            self.contact = None
        else:
            if ffrf_patches is not None:
                raise ValueError(f"ffrf_patches is for sole='ffrf' or 'modal', not {sole!r}")
            self.sole = build_sole(sole, sole_model=sole_model)
            self.contact = PointSoleContact(self.sole, self.terrain, n_feet=2, step_size=self.step_size)
        self.ffrf_soles = []
        #: with the flexible soles, how the Newton matrix is renewed: "swap" (on every
        #: contact-set change, only the contact's share, cosim.ffrf_sole.jacobian:
        #: ffrf, whose body Exudyn differentiates numerically, ~2.6x faster walking)
        #: or "exudyn" (Exudyn's modified Newton, recomputed when it converges slowly:
        #: modal, whose full matrix is cheap)
        self.newton_jacobian = "swap" if sole == "ffrf" else "exudyn"
        self.sensors = SimulatedSensors(noise, seed)
        self.mass = self.robot.mass
        self.joint_names = list(self.robot.joint_names)
        r = self.robot
        self._sole_fids = [r.frame_id(n) for n in SOLE_FRAMES]
        self._ft_fids = [r.frame_id(n) for n in FT_FRAMES]
        self._imu_fid = r.frame_id("pelvis_imu")
        self._pelvis_fid = r.frame_id("pelvis")
        self._body_boxes = self._make_body_boxes()
        self._qp = np.zeros(r.model.nq)
        self._vp = np.zeros(r.model.nv)
        self._T = np.eye(r.n)
        self.mbs = None
        self.t = 0.0
        self.stats = {"steps": 0, "pre_step_s": 0.0, "solver_s": 0.0}

    # ------------------------------------------------------------------ building
    def reset(self, q_joints, base_xy_yaw=(0.0, 0.0, 0.0)) -> None:
        """Place the robot standing in posture ``q_joints`` (34,) [rad] with the
        feet's midpoint at ``base_xy_yaw[:2]`` [m] and yaw ``base_xy_yaw[2]`` [rad],
        settle, and set ``t = 0``."""
        import exudyn as exu
        import exudyn.itemInterface as eii

        q_joints = np.asarray(q_joints, dtype=float)
        if q_joints.shape != (N_JOINTS,) or not np.all(np.isfinite(q_joints)):
            raise ValueError(
                f"q_joints must be {N_JOINTS} finite joint angles (rad) in "
                f"JOINT_NAMES order, got shape {q_joints.shape}"
            )
        b = np.asarray(base_xy_yaw, dtype=float)
        if b.shape != (3,) or not np.all(np.isfinite(b)):
            raise ValueError(f"base_xy_yaw must be 3 finite numbers (x [m], y [m], yaw [rad]), got {base_xy_yaw!r}")
        self.close()
        q0 = self._placement(q_joints, b)
        self.sc = exu.SystemContainer()
        mbs = self.sc.AddSystem()
        self.mbs = mbs
        n = self.robot.n
        self.robot.add_to(mbs, q0)
        self.targets = ServoTargets(q_joints)
        if self.ffrf is not None:
            # the soles' per-step linearization multiplies ~100 x 250 matrices: a
            # multithreaded BLAS is several times slower there than one thread
            from threadpoolctl import threadpool_limits

            self._blas_limit = threadpool_limits(limits=1, user_api="blas")
            self._add_ffrf_soles(mbs, q0)
        else:
            self._contact_obj = mbs.AddObject(
                eii.ObjectGenericODE2(
                    nodeNumbers=[self.robot.node],
                    massMatrix=np.zeros((n, n)),
                    stiffnessMatrix=np.zeros((n, n)),
                    dampingMatrix=np.zeros((n, n)),
                    forceVector=[0.0] * n,
                    visualization=eii.VObjectGenericODE2(show=False),
                )
            )
            assert self.contact is not None  # point soles when there are no flexible ones
            self.contact.reset()
        self._push_load = None
        self._pushing = False  # not while settling
        self.push_impulse_applied = np.zeros(3)
        if self.push is not None:
            pelvis = self.robot.table.bodies[0]
            marker = mbs.AddMarker(
                eii.MarkerKinematicTreeRigid(
                    objectNumber=self.robot.object,
                    linkNumber=self.robot.link_of_body[pelvis.name],
                    localPosition=[float(v) for v in pelvis.com],
                )
            )
            self._push_load = mbs.AddLoad(eii.LoadForceVector(markerNumber=marker, loadVector=[0.0, 0.0, 0.0]))
        mbs.SetPreStepUserFunction(lambda mbs_, t_: True)  # replaced in _start_worker
        mbs.Assemble()
        ss = simulation_settings(self.step_size, flexible=self.ffrf is not None)
        self.ss = ss
        self.solver = exu.MainSolverImplicitSecondOrder()
        self.solver.InitializeSolver(mbs, ss)
        self._swap = None
        if self.ffrf is not None and self.newton_jacobian == "swap":
            from cosim.ffrf_sole.jacobian import ContactSwapJacobian

            self._swap = ContactSwapJacobian(mbs, self.ffrf_soles, self.ffrf[0].contact_damping, max_age=SWAP_MAX_AGE)
            self.solver.SetUserFunctionComputeNewtonJacobian(mbs, self._swap)
        self._t_exu = 0.0
        self._t_offset = 0.0
        self._cache = None
        self.t = 0.0
        self._start_worker()
        if self.settle_time > 0:
            self._run_until(self.settle_time)
        self._t_offset = self._t_exu
        self.t = 0.0
        self._pushing = self._push_load is not None
        self.targets.t0 = -1.0  # hold q_joints
        self.stats = {"steps": 0, "pre_step_s": 0.0, "solver_s": 0.0}

    # ------------------------------------------------------------------ stepping
    def _pre_step(self, mbs, t):
        """Servo targets and contact linearization for the step ending at ``t``
        (Exudyn passes the end time; the coordinates are those at the step start)."""
        c0 = time.perf_counter()
        sd = mbs.systemData
        n = self.robot.n
        q = np.asarray(sd.GetODE2Coordinates())[:n]
        v = np.asarray(sd.GetODE2Coordinates_t())[:n]
        q_ref, dq_ref = self.targets.reference(t - self._t_offset)
        self.robot.servo_step(q, v, q_ref, dq_ref)
        if self._pushing:
            h = self._ho.solver.it.currentStepSize
            f = self.push.force_over(t - h - self._t_offset, h)
            self.push_impulse_applied += f * h
            mbs.SetLoadParameter(self._push_load, "loadVector", f.tolist())
        if self.ffrf is not None:  # the soles' contact acts within Newton
            changed = False
            for sole in self.ffrf_soles:
                sole.pre_step(mbs, self.step_size)
                changed |= sole.set_changed
            if changed and self._swap is not None:
                # a new contact set changes K in the soles' soft modal directions: the
                # modified Newton would converge slowly on the old matrix; with the
                # contact swap the new one costs a swap, not a numerical Jacobian of
                # the FFRF bodies. (The modal sole is left to the modified Newton's own
                # updates: on gravel its set changes in 44 of 100 steps, and asking for
                # a matrix at each cost more than the iterations it saves: paper_gravel
                # CPU-time RTF 0.40 with, 0.48 without; paper_flat 0.51 and 0.61.)
                mbs.solverSignalJacobianUpdate = True
                self._swap.contact_changed = True
            self.stats["steps"] += 1
            self.stats["pre_step_s"] += time.perf_counter() - c0
            return True
        R, p, vf, wf, J = self._feet(q, v, jacobians=True)
        res = self.contact.evaluate(R, p, vf, wf, update=True, linearize=True)
        K, D, f = generalized_contact(J, res.wrench, res.K, res.D, q, v)
        obj = self._contact_obj
        mbs.SetObjectParameter(obj, "stiffnessMatrix", K)
        mbs.SetObjectParameter(obj, "dampingMatrix", D)
        mbs.SetObjectParameter(obj, "forceVector", f.tolist())
        self.stats["steps"] += 1
        self.stats["pre_step_s"] += time.perf_counter() - c0
        return True

    def advance(self, q_cmd, duration: float = 0.005) -> None:
        """Integrate ``duration`` [s] (a multiple of the step size) with the servo
        targets moving linearly from the previous command to ``q_cmd`` (34,) [rad]."""
        if self.mbs is None:
            raise ValueError("call reset(q_joints) before advance()")
        q_cmd = np.asarray(q_cmd, dtype=float)
        if q_cmd.shape != (N_JOINTS,) or not np.all(np.isfinite(q_cmd)):
            raise ValueError(f"q_cmd must be {N_JOINTS} finite joint angles (rad), got shape {q_cmd.shape}")
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be a positive time in s, got {duration!r}")
        n = int(round(duration / self.step_size))
        if n < 1 or abs(n * self.step_size - duration) > 1e-9:
            raise ValueError(f"duration {duration} s must be a multiple of the step size {self.step_size} s")
        self.targets.command(q_cmd, self.t, duration)
        self._run_until(self._t_exu + n * self.step_size)
