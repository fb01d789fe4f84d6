"""Whole-body QP: differential inverse kinematics for a position-controlled humanoid.

Each 5 ms tick the controller asks for one configuration step ``Δq`` (a tangent
vector of the Pinocchio configuration space, size ``nv``) minimizing

    Σ_tasks w_t ‖J_t Δq − k_t e_t‖²  +  w_p ‖Δq_j + k_p (q_j − q_j^hs)‖²  +  w_d ‖Δq‖²

subject to the joint position limits ``q_lo + m ≤ q_j + Δq_j ≤ q_hi − m`` and the joint
velocity limits ``|Δq_j| ≤ s · v_max · dt`` (a box on Δq), then integrates ``q ← q ⊕ Δq`` (``pinocchio.integrate``). The tasks are

- CoM: ``e = c^ref − c`` (world frame, m);
- each foot's sole frame (``r_sole``, ``l_sole``), 6D: ``e = log6(X_sole⁻¹ X^ref)`` in
  the sole frame itself (Pinocchio's ``LOCAL`` Jacobian and error), m and rad;
- the pelvis and the torso kept upright: their orientation error to ``R_z(ψ)``, where ψ
  is the mean yaw of the two foot targets (or a given yaw), rad;
- posture regularization toward half-sitting (``q^hs``), joints only.

Gains ``k_t`` are per tick (1 = try to remove the whole error this tick, which is what a
position-controlled robot wants); weights make the feet dominant, then the CoM, then
orientations, with posture and damping small enough that a feasible target is reached to
well under a millimetre (see ``tests/test_wbc.py``).

State: the *commanded* configuration (the robot is position controlled, so the
controller integrates its own command; the measured configuration only enters through
the stabilizer's references, see ``walking_control.controller``). The free-flyer part of
that commanded configuration lives in the same world frame as the foot references: the
stance-foot tasks pin it there, which is the same "contacts do not translate" anchoring
the observer uses.

Every task is written in the world frame with the free-flyer's tangent in the base frame
(Pinocchio's convention), and the upright target follows the feet's yaw, so translating
and yawing the whole scene (robot and targets) leaves the joint commands unchanged.

Solve (``walking_control.wbc_kernels``, measured in ``benchmarks/bench_controller.py``):
the dense task rows go into one ``(m, nv)`` array — the CoM's from Pinocchio, the task
frames' written from the joint Jacobians by the tick's kernel (``qp_tick``), which also
computes the task errors, forms ``H``, ``g`` and the minimizer without the box by
Cholesky, and the task norms the log reads, in one call. The QP is
strictly convex, so when that minimizer is inside the box it is the QP's solution;
otherwise (a joint at its velocity or position bound) ProxSuite (dense, warm started)
solves the box QP with the same ``H``, ``g``. On the paper's plan the box is never
active.
"""

from __future__ import annotations

import math

import numpy as np

from walking_control.wbc_config import WbcConfig, qp_variables
from walking_control.wbc_kernels import assemble_and_solve, qp_tick, task_norms

__all__ = ["WbcConfig", "WholeBodyQP", "yaw_of", "mean_yaw"]


def mean_yaw(yaw_a: float, yaw_b: float) -> float:
    """The mean of two yaws (rad) along the shorter arc between them: b + wrap(a − b)/2."""
    d = yaw_a - yaw_b
    return yaw_b + 0.5 * math.atan2(math.sin(d), math.cos(d))


def yaw_of(R: np.ndarray) -> float:
    """Yaw (rad) of the x axis of rotation ``R`` projected on the ground plane."""
    return float(np.arctan2(R[1, 0], R[0, 0]))


class WholeBodyQP:
    """Differential-IK QP (ProxSuite dense, warm started) on a floating-base Pinocchio model.

    Parameters
    ----------
    model: ``pinocchio.Model`` with a free-flyer root and the frames named in ``config``.
    q0: (nq,) initial commanded configuration (e.g. half-sitting).
    config: ``WbcConfig``.
    q_posture: (nq,) posture target (defaults to ``q0``).
    """

    def __init__(self, model, q0, config: WbcConfig | None = None, q_posture=None):
        import pinocchio as pin
        from proxsuite import proxqp

        self._pin = pin
        self.config = config or WbcConfig()
        cfg = self.config
        self.model = model
        self.data = model.createData()
        nq, nv = model.nq, model.nv
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != (nq,) or not np.isfinite(q0).all():
            raise ValueError(f"q0 must be a finite ({nq},) configuration, got shape {q0.shape}")
        self.q = q0.copy()
        self.q_posture = (q0 if q_posture is None else np.asarray(q_posture, dtype=float)).copy()
        self.nq, self.nv, self.nj = nq, nv, nv - 6

        def fid(name):
            if not model.existFrame(name):
                raise ValueError(f"frame {name!r} is not in the Pinocchio model")
            return model.getFrameId(name)

        self._fid = {
            "right": fid(cfg.right_foot_frame),
            "left": fid(cfg.left_foot_frame),
            "pelvis": fid(cfg.pelvis_frame),
            "torso": fid(cfg.torso_frame),
        }
        # QP variables (the free flyer and the joints that are not held) and their limits
        var = qp_variables(model, cfg)
        self.active_joints = var.active_joints
        self._act = var.indices
        self._actj = self._act[6:] - 6  # indices into the joint vectors
        na = self.n_var = len(self._act)
        self.q_lo, self.q_hi, self.v_max = var.q_lo, var.q_hi, var.v_max

        # the QP's kinematics: the model reduced to its variables, the held joints locked
        # at their commanded angles (pinocchio.buildReducedModel; rebuilt by ``reset`` if
        # those angles change)
        self._locked = var.locked
        self._frame_names = {
            "right": cfg.right_foot_frame,
            "left": cfg.left_foot_frame,
            "pelvis": cfg.pelvis_frame,
            "torso": cfg.torso_frame,
        }
        self._build_reduced(self.q)

        # preallocated assembly buffers: rows = com 3, feet 12, pelvis 3, torso 3
        self._m = 21
        nv = na
        self._A = np.zeros((self._m, nv))
        self._zeros_var = np.zeros(nv)
        self._e = np.zeros(self._m)
        self._sw = np.zeros(self._m)  # sqrt of weights per row
        self._sw[0:3] = np.sqrt(cfg.w_com)
        self._sw[3:15] = np.sqrt(cfg.w_foot)
        self._sw[15:18] = np.sqrt(cfg.w_pelvis)
        self._sw[18:21] = np.sqrt(cfg.w_torso)
        self._diag = np.full(nv, cfg.w_damping)
        self._diag[6:] += cfg.w_posture
        self._lb = np.full(nv, -1e3)
        self._ub = np.full(nv, 1e3)
        self._g = np.zeros(nv)

        self._qp = proxqp.dense.QP(nv, 0, 0, True)
        s = self._qp.settings
        s.eps_abs = cfg.eps_abs
        s.eps_rel = 0.0
        s.max_iter = cfg.max_iter
        s.verbose = False
        s.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        self._initialized = False
        self._SOLVED = proxqp.PROXQP_SOLVED
        #: whether the last QP solve succeeded (ProxSuite status PROXQP_SOLVED, finite step)
        self.solved = True
        self._qj_idx = 7 + self._actj  # active joints in q
        self._q_post_act = self.q_posture[self._qj_idx].copy()
        self._stepped = False
        self._ax = np.zeros(self._m)  # A x of the last tick (with the norms)
        self._err, self._res = np.zeros(4), np.zeros(4)  # its task error and residual norms
        self._norms_now = False  # whether _err, _res, _ax are those of the last tick's A, x, e
        self._iter = 0
        #: whether the last tick's unconstrained minimizer left the box (ProxSuite solved it)
        self.box_active = False
        self._H = np.zeros((nv, nv))
        self._L = np.zeros((nv, nv))
        self._x = np.zeros(nv)
        self._blocks = np.array([0, 3, 9, 15])
        self._R_up = np.eye(3)
        self._yaw_up = 0.0
        self._fw = (1.0, 1.0)
        self._wk_post = cfg.w_posture * cfg.k_posture
        self._vdt = cfg.velocity_scale * self.v_max * cfg.dt
        self._q_lo_m = self.q_lo + cfg.position_margin
        self._q_hi_m = self.q_hi - cfg.position_margin
        if np.any(self._q_lo_m > self._q_hi_m):
            raise ValueError("wbc.position_margin leaves no range for some joint")
        self._k_rows = np.concatenate([np.full(3, cfg.k_com), np.full(12, cfg.k_foot), np.full(6, cfg.k_orientation)])
        self._scale_e = bool(np.any(self._k_rows != 1.0))

    # ------------------------------------------------------------------ helpers
    @property
    def joints(self) -> np.ndarray:
        """(nj,) commanded joint angles, rad (copy)."""
        return self.q[7:].copy()

    def reset(self, q) -> None:
        """Set the commanded configuration (e.g. at start-up or after a safe hold)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,) or not np.isfinite(q).all():
            raise ValueError(f"reset needs a finite ({self.nq},) configuration")
        self.q = q.copy()
        if not np.array_equal(q[self._held_idx], self._held_q):
            self._build_reduced(self.q)

    def _build_reduced(self, q) -> None:
        """The model reduced to the QP's variables, held joints locked at their angles in q."""
        pin, model = self._pin, self.model
        rm = pin.buildReducedModel(model, self._locked, q) if self._locked else model
        idx_q, idx_v = list(range(7)), list(range(6))
        for j in range(2, rm.njoints):
            full = model.joints[model.getJointId(rm.names[j])]
            idx_q += list(range(full.idx_q, full.idx_q + full.nq))
            idx_v += list(range(full.idx_v, full.idx_v + full.nv))
        if idx_v != self._act.tolist():  # pragma: no cover - buildReducedModel keeps the order
            raise ValueError("the reduced model's variables do not match the QP's")
        self._rmodel, self._rdata = rm, rm.createData()
        # live views of the reduced data's joint Jacobians and CoM (data.com[0]), held from
        # here: each tick's kinematics pass rewrites them in place
        self._rJ, self._rcom0 = self._rdata.J, self._rdata.com[0]
        self._q_r_idx = np.array(idx_q)
        self._held_idx = np.setdiff1d(np.arange(7, self.nq), self._q_r_idx)
        self._held_q = q[self._held_idx].copy()
        self._rfid = {k: rm.getFrameId(n) for k, n in self._frame_names.items()}
        self._rfid4 = tuple(self._rfid[k] for k in ("right", "left", "pelvis", "torso"))
        # the columns of the joints that support each task frame (right, left, pelvis, torso)
        self._cols = np.zeros((4, rm.nv))
        for f, key in enumerate(("right", "left", "pelvis", "torso")):
            for j in rm.supports[rm.frames[self._rfid[key]].parentJoint]:
                if j > 0:
                    self._cols[f, rm.joints[j].idx_v : rm.joints[j].idx_v + rm.joints[j].nv] = 1.0

    def kinematics(self, q=None) -> dict:
        """CoM (3,) and world poses (4×4) of the task frames at ``q`` (default: commanded)."""
        pin = self._pin
        q = self.q if q is None else np.asarray(q, dtype=float)
        data = self.model.createData()
        com = pin.centerOfMass(self.model, data, q)
        pin.updateFramePlacements(self.model, data)
        out = {"com": np.array(com)}
        for k, f in self._fid.items():
            out[k] = data.oMf[f].homogeneous.copy()
        return out

    # ------------------------------------------------------------------ the tick
    def step(self, com_ref, X_W_right, X_W_left, yaw_ref: float | None = None, foot_weights=(1.0, 1.0)) -> np.ndarray:
        """One QP tick toward the targets; returns the new commanded joints (nj,), rad.

        com_ref: (3,) CoM target in W, m. X_W_right / X_W_left: target poses of the sole
        frames in W, (4, 4) homogeneous matrices or ``pinocchio.SE3``. yaw_ref: upright
        target yaw, rad (default: mean of the feet targets' yaw). foot_weights:
        multipliers of ``w_foot`` for (right, left). A non-finite target raises
        ``ValueError`` (the commanded configuration is left unchanged).
        """
        pin = self._pin
        model, data, cfg = self._rmodel, self._rdata, self.config
        SR = X_W_right.homogeneous if isinstance(X_W_right, pin.SE3) else np.asarray(X_W_right, dtype=float)
        SL = X_W_left.homogeneous if isinstance(X_W_left, pin.SE3) else np.asarray(X_W_left, dtype=float)
        if SR.shape != (4, 4) or SL.shape != (4, 4):
            raise ValueError("WholeBodyQP.step: the feet targets must be (4, 4) poses or pinocchio.SE3")
        q = self.q
        q_r = q[self._q_r_idx]
        # one forward pass: the CoM Jacobian, the CoM (data.com[0]) and, on the way, the
        # joint Jacobians data.J and placements data.oMi (what computeJointJacobians gives;
        # tests/test_wbc.py checks the task rows against Pinocchio's frame Jacobians)
        A, e, sw = self._A, self._e, self._sw
        A[0:3] = pin.jacobianCenterOfMass(model, data, q_r, False)
        com = self._com_before = self._rcom0
        # feet: 6D error in the sole frame (LOCAL), e = log6(X_W_sole⁻¹ X_W_target);
        # upright pelvis and torso, yaw following the feet: log3(R_frameᵀ R_up)
        # (their Jacobian rows: LOCAL, from the joint Jacobians data.J, in ``qp_tick``)
        place = pin.updateFramePlacement
        fR, fL, fP, fT = self._rfid4
        if yaw_ref is None:
            yaw_ref = mean_yaw(yaw_of(SR[:3, :3]), yaw_of(SL[:3, :3]))
        R_up = self._R_up
        if yaw_ref != self._yaw_up:
            c, s_ = math.cos(yaw_ref), math.sin(yaw_ref)
            R_up[0, 0], R_up[0, 1], R_up[1, 0], R_up[1, 1] = c, -s_, s_, c
            self._yaw_up = yaw_ref
        c_ref = np.asarray(com_ref, dtype=float)
        if c_ref.shape != (3,):
            raise ValueError(f"WholeBodyQP.step: com_ref must be a (3,) position in m, got shape {c_ref.shape}")
        XR, XL, XP, XT = place(model, data, fR), place(model, data, fL), place(model, data, fP), place(model, data, fT)
        if foot_weights[0] != self._fw[0] or foot_weights[1] != self._fw[1]:
            self._fw = (float(foot_weights[0]), float(foot_weights[1]))
            sw[3:9] = math.sqrt(cfg.w_foot * self._fw[0])
            sw[9:15] = math.sqrt(cfg.w_foot * self._fw[1])
        # the task errors e = k_t e_t; the posture: w_p ‖Δq_j − k_p (q^hs_j − q_j)‖²  →
        # g_j −= w_p k_p (q^hs_j − q_j); box: position limits (with margin), clipped to the
        # velocity limits |Δq| ≤ v dt (lo ≤ hi always: a joint beyond a limit is driven
        # back at most at full speed); the minimizer without the box (Cholesky) and its
        # task norms: one kernel (``qp_tick``); ProxSuite only if it leaves the box
        H, g, x, L, lb, ub = self._H, self._g, self._x, self._L, self._lb, self._ub
        missed, code = qp_tick(
            self._rJ, self._cols, e, c_ref, com, XR.homogeneous, SR, XL.homogeneous, SL, XP.homogeneous,
            XT.homogeneous, R_up, self._k_rows, self._scale_e, A, sw, self._diag, self._wk_post, self._q_post_act, q,
            self._qj_idx, self._q_lo_m, self._q_hi_m, self._vdt, lb, ub, H, g, L, x, self._blocks, self._err,
            self._res, self._ax,
        )  # fmt: skip
        if missed:  # a rotation beyond π/2 (pose_kernels): Pinocchio's logarithms
            e[3:9] = pin.log6(XR.actInv(pin.SE3(SR))).vector
            e[9:15] = pin.log6(XL.actInv(pin.SE3(SL))).vector
            e[15:18] = pin.log3(XP.rotation.T @ R_up)
            e[18:21] = pin.log3(XT.rotation.T @ R_up)
            if self._scale_e:
                e *= self._k_rows
            code = assemble_and_solve(
                A, sw, e, self._diag, self._wk_post, self._q_post_act, q, self._qj_idx, self._q_lo_m, self._q_hi_m,
                self._vdt, lb, ub, H, g, L, x,
            )  # fmt: skip
        self._norms_now = code == 1 and not missed  # task_norms done by qp_tick
        if code < 0:
            raise ValueError("WholeBodyQP.step: non-finite target (CoM, foot pose or yaw)")
        inside = code == 1
        self.box_active = not inside
        if inside:
            self._iter = 0
        else:
            qp = self._qp
            if not self._initialized:
                qp.init(H, g, None, None, None, None, None, self._lb, self._ub)
                self._initialized = True
            else:
                qp.update(H=H, g=g, l_box=self._lb, u_box=self._ub, update_preconditioner=False)
            qp.solve()
            self._iter = int(qp.results.info.iter)
            if qp.results.info.status == self._SOLVED:
                x[:] = qp.results.x
            else:
                x[:] = math.nan
        # integrate only a finite step (solved); otherwise hold the command
        # (inside the box x is finite; else x·0 is NaN iff some x is not finite)
        self.solved = inside or math.isfinite(float(x @ self._zeros_var))
        if not self.solved:
            x[:] = 0.0
        self._stepped = True
        q_new = q.copy()
        q_new[self._q_r_idx] = pin.integrate(model, q_r, x)
        self.q = q_new
        return q_new[7:].copy()

    @property
    def dq(self) -> np.ndarray:
        """(nv,) the last tick's configuration step (zero outside the QP's variables, and
        when the step was not solved)."""
        dq = np.zeros(self.nv)
        if self._stepped:
            dq[self._act] = self._x
        return dq

    @property
    def residuals(self) -> dict:
        """Last tick: task errors before the step (``*_err``) and the linearized
        residuals after it (``com``, ``right``, ``left``, ``upright``), m / rad, plus the
        ProxSuite iteration count and primal residual."""
        if not self._stepped:
            return {}
        e, r, _ = self.task_summary()
        return {
            "com": float(r[0]),
            "right": float(r[1]),
            "left": float(r[2]),
            "upright": float(r[3]),
            "com_err": float(e[0]),
            "right_err": float(e[1]),
            "left_err": float(e[2]),
            "upright_err": float(e[3]),
            "qp_iter": float(self._iter),
            "qp_pri_res": float(self._qp.results.info.pri_res) if self.box_active else 0.0,
        }

    @property
    def qp_iterations(self) -> int:
        """ProxSuite iterations of the last solve (0: the Cholesky minimizer was inside the box)."""
        return self._iter

    def task_summary(self) -> tuple:
        """The last tick's (errors (4,), residuals (4,), predicted CoM (3,)), new arrays
        computed when asked (``wbc_kernels.task_norms``): the task error norms [com,
        right, left, upright] before the step (m / rad, 6D norms mix m and rad), the
        linearized residual norms after it, and the CoM of the new command to first order
        c + J_c Δq (m, world). Before the first step: zeros, zeros and NaN."""
        if not self._stepped:
            return np.zeros(4), np.zeros(4), np.full(3, np.nan)
        if not self._norms_now:  # not done by the tick's kernel (ProxSuite solved the QP)
            task_norms(self._A, self._x, self._e, self._blocks, self._err, self._res, self._ax)
            self._norms_now = True
        return self._err.copy(), self._res.copy(), self._com_before + self._ax[0:3]
