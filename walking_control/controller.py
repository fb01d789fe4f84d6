"""The walking controller: every block of the paper's Fig. 2, composed once per tick.

``Controller(plan, sole, mode, config, model).step(sensors, t) -> q_cmd (34,)``:

    WPG (walking_control.wpg)          P^d_COM, Ṗ^d_COM, P^d_ZMP, foot references, phase
      → observer (observer)            COM, COM velocity, ZMP, per-foot μ from the sensors
      → ZMP-COM tracking (zmp_com)     P^c_ZMP                  [closed_loop only]
      → distribution (distribution)    per-foot F^c_i, CoP^c_i → μ^c_i (sole frames)
      → admittance (admittance)        foot pose offsets δ_i    [closed_loop only]
      → whole-body QP (wbc)            joint position commands

Modes (the paper's ablation):

- ``closed_loop`` — the paper: ZMP-COM feedback, force distribution of the commanded
  ZMP (net force from the *measured* COM), foot admittance on the support feet
  (planned support; k_f law of the ``SoleModel``: "dsp"/"ssp" by phase, or "fitted").
- ``open_loop`` — the WPG plus an offline sole-deformation compensation: each support
  foot is lowered and tilted by the static deformation the ``SoleModel`` predicts under
  its *planned* wrench (the distribution of the reference ZMP with the reference COM),
  δ = −K6⁻¹ w^d (w^d the wrench the sole exerts on the foot at the top-face centre; the
  foot pushes the plate with −w^d). It depends on the plan only, so it could be
  tabulated offline; it is evaluated each tick. No ZMP-COM feedback, no admittance.
- ``rigid`` — the WPG tracked as if the soles were rigid: feet at their references.

In every mode the observer and the distribution run, so the log has the same signals.

Whole-body targets: the CoM task tracks (P^d_COM, z_c) — during the first
``startup_blend_time`` seconds after the first tick blended (cosine) from the
half-sitting COM, so the first tick does not ask for a jump; each foot's sole frame tracks its reference pose composed
with its offset ``X_ref · (exp(θ), p)`` (offset δ = [p, θ] in the sole frame); pelvis
and torso upright with the feet's mean yaw.

Frames: the plan's world frame (sole frames at z = 0 on flat ground, the foam's bottom
face ``sole_thickness`` below). The observer anchors the floating base at the *planned*
sole positions of the feet that carry the weight (``walking_control.observer``).

Start-up: the commanded configuration starts in half-sitting
(``robot_model.half_sitting_q``), placed on the plan's initial stance (its feet midpoint
and mean yaw). Bad input: a plan whose foot references go beyond
leg reach raises ``ValueError`` at construction (``check_reach``: the hip-pitch joint
estimated from the COM reference and the half-sitting hip/COM offset must stay within
thigh + shank − ``reach_margin`` of the ankle, at every ``reach_check_period`` of the
plan); a non-finite sensor value raises ``ValueError`` (``SensorReadings.validate``)
before anything is commanded — never a NaN command. A QP failure holds the last command.

``log`` (property): dict of numpy arrays, one row per tick — see ``LOG_KEYS``; per-foot
signals have ``_right`` / ``_left`` suffixes; ``time_*_us`` is each block's wall time.

Parts in their own modules: the log's layout and buffer (``controller_log``), touchdowns
and foot anchors (``landing_tracker``), the feet targets and their command-world offsets
(``command_world``), the plan's leg-reach check (``reach``).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from sole_fem.gait import SIDES
from sole_fem.geometry import rot_z
from walking_control.admittance import AdmittanceController, wrench_from_mu
from walking_control.command_world import CommandWorld, feet_matrices
from walking_control.config import MODES, ControllerConfig
from walking_control.controller_log import BLOCKS, LOG_KEYS, TickLog
from walking_control.distribution import ForceDistributor
from walking_control.landing_tracker import LandingTracker
from walking_control.leg_reach import LegReach
from walking_control.observer import Observer
from walking_control.odometry import LegOdometry
from walking_control.online_wpg import OnlinePattern
from walking_control.safety import FLAGS, SensorGuard
from walking_control.sensors import SensorReadings
from walking_control.supervisor import MODES as FALLBACK_MODES
from walking_control.supervisor import Supervisor
from walking_control.tp_estimator import TpEstimator
from walking_control.wbc import WholeBodyQP, mean_yaw
from walking_control.wpg import FootstepPlan, WalkingPattern
from walking_control.zmp_com import ZmpComTracker

__all__ = ["Controller", "LOG_KEYS", "BLOCKS"]


class Controller:
    """The paper's stabilizer around a whole-body QP (see module docstring).

    plan: ``walking_control.wpg.FootstepPlan`` (or an already generated
    ``WalkingPattern``); sole: ``sole_fem.model.SoleModel``; mode: one of ``MODES``;
    config: ``ControllerConfig``; model: Pinocchio model (default: the HRP-4-class one).
    """

    def __init__(self, plan, sole, mode: str = "closed_loop", config: ControllerConfig | None = None, model=None):
        import pinocchio as pin

        from walking_control.robot_model import build_pinocchio_model, half_sitting_q, load_robot_table

        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.mode = mode
        self.config = config if config is not None else ControllerConfig()
        if not isinstance(self.config, ControllerConfig):
            raise ValueError("config must be a walking_control.config.ControllerConfig")
        self.config.validate()
        cfg = self.config
        for attr in ("J", "K6", "kf", "thickness"):
            if not hasattr(sole, attr):
                raise ValueError(f"sole must be a sole_fem.model.SoleModel (missing {attr!r})")
        self.sole = sole
        self.model = model if model is not None else build_pinocchio_model()
        if self.model.nv - 6 != 34:
            raise ValueError(f"the controller drives 34 joints; the model has {self.model.nv - 6}")
        mass = float(pin.computeTotalMass(self.model))
        if abs(mass - cfg.distribution.mass) > 1e-3 * mass:
            raise ValueError(f"distribution.mass = {cfg.distribution.mass} kg but the robot model weighs {mass:.3f} kg")
        # the online pattern replans only in closed loop: open_loop and rigid are the
        # paper's feed-forward baselines and keep its offline pattern whatever the preset
        self.online = bool(cfg.wpg.online) and mode == "closed_loop"
        wpg_cfg = dataclasses.replace(cfg.wpg, online=self.online)
        if isinstance(plan, WalkingPattern):
            plan = plan.plan
        if not isinstance(plan, FootstepPlan):
            raise ValueError("plan must be a walking_control.wpg.FootstepPlan or WalkingPattern")
        self.plan = plan
        self.live = OnlinePattern(plan, wpg_cfg)
        self.pattern = self.live.offline
        if abs(self.plan.com_height - cfg.zmp_com.com_height) > 1e-9:
            raise ValueError(
                f"the plan's COM height {self.plan.com_height} m differs from "
                f"zmp_com.com_height = {cfg.zmp_com.com_height} m"
            )
        if abs(self.pattern.dt - cfg.controller.dt) > 1e-12:
            raise ValueError(
                f"the pattern is sampled at {self.pattern.dt} s, the controller runs at {cfg.controller.dt} s"
            )
        fc = self.pattern.final_com
        self.final_com_ref = np.array([fc[0], fc[1], self.plan.com_height])
        self.dt = cfg.controller.dt
        self.h_sole = float(cfg.observer.sole_thickness)
        if abs(self.h_sole - float(sole.thickness)) > 1e-9:
            raise ValueError(
                f"observer.sole_thickness = {self.h_sole} m differs from the sole model's thickness {sole.thickness} m"
            )

        table = load_robot_table()
        q_hs = half_sitting_q(self.model, table)
        cc = cfg.controller
        self.reach = LegReach(self.model, q_hs, cc.reach_margin, cc.reach_check_period)
        # start-up: half-sitting, placed on the plan's initial stance (midpoint, mean yaw)
        r0, l0 = self.plan.initial_right, self.plan.initial_left
        X0 = pin.SE3(rot_z(mean_yaw(r0[2], l0[2])), np.array([0.5 * (r0[0] + l0[0]), 0.5 * (r0[1] + l0[1]), 0.0]))
        self.q0 = q_hs.copy()
        self.q0[:7] = pin.SE3ToXYZQUAT(X0 * pin.XYZQUATToSE3(q_hs[:7]))
        self.check_reach()

        self.wbc = WholeBodyQP(self.model, self.q0, cfg.wbc)
        self.observer = Observer(self.model, cfg.observer, sole_K6=sole.K6)
        self.tracker = ZmpComTracker(cfg.zmp_com)
        self.distributor = ForceDistributor(cfg.distribution)
        self.admittance = AdmittanceController(sole, cfg.admittance)
        self._K6_inv = np.linalg.inv(np.asarray(sole.K6, dtype=float))
        d = self.model.createData()
        self.com0 = np.array(pin.centerOfMass(self.model, d, self.q0))
        self._kf_law = cfg.controller.kf_law
        self._has_offsets = mode != "rigid"
        self.odometry = (
            LegOdometry(cfg.odometry, self.plan.initial_right, self.plan.initial_left)
            if cfg.odometry.anchors == "measured"
            else None
        )
        self.tp_estimator = TpEstimator(cfg.tp_estimator, cfg.zmp_com.tp, self.dt)
        self.guard = SensorGuard(self.model, cfg.safety, mass, self.dt, cfg.zmp_com.gravity)
        self.supervisor = Supervisor(cfg.safety, self.dt)
        self._qp_ok = True
        self._contact_prev = (True, True)
        # command-world offsets of the feet targets (online pattern)
        self.command_world = CommandWorld(self.dt, cfg.odometry.swing_target)
        self.landings_tracker = LandingTracker(self.plan, self.live, self.observer, self.odometry, self.online, self.dt)
        self._t_first: float | None = None
        self._SE3 = pin.SE3
        self._pin = pin
        self._log = TickLog(int(math.ceil(self.duration / self.dt)) + 400)

    # ------------------------------------------------------------------ reach
    def check_reach(self) -> None:
        """Raise ``ValueError`` if the plan asks a leg to reach farther than it can."""
        self.reach.check(self.pattern, self.duration, self.plan.com_height)

    # ------------------------------------------------------------------ logging
    @property
    def log(self) -> dict:
        """Every internal signal, one row per tick (copies; see ``LOG_KEYS``)."""
        return self._log.as_dict()

    @property
    def duration(self) -> float:
        """When the walk ends as now planned (s): the plan's duration, shifted by early
        and late landings and shortened by a safe stop."""
        return float(self.live.duration)

    @property
    def mode_now(self) -> str:
        """The fallback mode now: "nominal", "degraded" or "safe_stop"."""
        return self.supervisor.mode

    @property
    def events(self) -> list:
        """Every landing, replan, wait and fallback event, time-ordered (dicts)."""
        ev = [dict(e) for e in self.live.events] + [dict(e) for e in self.supervisor.events]
        return sorted(ev, key=lambda e: e["t"])

    @property
    def landings(self) -> list:
        """The odometry's ``Landing`` records (empty with anchors at the plan)."""
        return list(self.odometry.landings) if self.odometry is not None else []

    def finished(self, t: float) -> bool:
        """True once the walk is over (t ≥ duration, s)."""
        return float(t) >= self.duration - 1e-9

    @property
    def q_command(self) -> np.ndarray:
        """(nq,) the commanded configuration (integrated floating base + joints)."""
        return self.wbc.q.copy()

    # ------------------------------------------------------------------ helpers
    def _compensation(self, mu_top) -> np.ndarray:
        """Static sole deformation under the wrench w the sole exerts on the foot:
        δ = −K6⁻¹ w (the foot pushes the plate with −w)."""
        if mu_top[2] <= 1e-9:
            return np.zeros(6)
        return -(self._K6_inv @ wrench_from_mu(mu_top))

    # ------------------------------------------------------------------ the tick
    def step(self, sensors: SensorReadings, t: float) -> np.ndarray:
        """One control tick at time t (s, the plan's clock: the walk starts at t = 0):
        returns the joint position commands (34,), rad. Never raises on sensor values
        (``walking_control.safety``); malformed readings (wrong shapes) raise ValueError."""
        T0 = time.perf_counter()
        cfg = self.config
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be finite (s), got {t!r}")
        sensors, flags = self.guard.check(sensors, self.wbc.q[7:])
        sup = self.supervisor
        mode_now = sup.update(t, flags, self._qp_ok, self.guard.reasons)
        degraded = mode_now != "nominal"
        if mode_now == "safe_stop" and not self.live.stopped:
            now = self.landings_tracker.feet_now() if self.odometry is not None else None
            if now is None:
                seg = self.live.segment
                now = {s_: (seg.feet[s_][0], seg.feet[s_][1], 0.0, seg.feet[s_][2]) for s_ in SIDES}
            self.live.stop(t, now)
        T1 = time.perf_counter()

        obs, ref, touchdown = self.landings_tracker.observe(sensors, t, degraded, checked=True)  # the guard's
        z_c = ref.com_height
        fR, fL = ref.foot_right, ref.foot_left
        T2 = time.perf_counter()

        closed = self.mode == "closed_loop" and not degraded
        if closed:
            com_for_force = obs.com[:2]
            zmp_cmd = self.tracker.update(ref.com, ref.comd, ref.zmp, com_for_force, obs.comd[:2], obs.zmp, self.dt)
        else:
            if self.mode == "closed_loop":
                self.tracker.reset()
            zmp_cmd = ref.zmp
            com_for_force = ref.com
        T3 = time.perf_counter()

        dist = self.distributor.distribute_feet(zmp_cmd, com_for_force, ref.phase, ref.stance, fR, fL, self.h_sole)
        mu_top = dist.mu_top  # top-face μ (2, 6): distribute_feet was given h_sole
        assert mu_top is not None
        mu_c_R, mu_c_L = mu_top[0], mu_top[1]
        #: the ZMP commanded this tick (after the support projection), world x, y (m)
        self.zmp_command = dist.zmp
        # ZMP lag: the command applied over the last tick against the ZMP measured now
        # (after the start-up blend: its COM target is not the pattern's)
        started = self._t_first is not None and t - self._t_first >= cfg.controller.startup_blend_time
        contact = (bool(obs.contact[0]), bool(obs.contact[1]))
        switch, self._contact_prev = contact != self._contact_prev, contact
        tp = self.tp_estimator.update(dist.zmp, obs.zmp, obs.zmp_valid and started, switch)
        if cfg.zmp_com.adapt_gains and closed and abs(tp - self.tracker.tp) > 0.02 * self.tracker.tp:
            self.tracker.set_tp(tp)
        T4 = time.perf_counter()

        support_R, support_L = bool(ref.contact_right), bool(ref.contact_left)
        adm = self.admittance
        if self.mode == "closed_loop":
            phase = "fitted" if self._kf_law == "fitted" else ref.phase
            # degraded: rigid tracking, the offsets leak back to the references; a
            # bridged F/T reading holds the offset
            modes = (
                "swing" if degraded else "hold" if flags & FLAGS["ft_right"] else "support" if support_R else "swing",
                "swing" if degraded else "hold" if flags & FLAGS["ft_left"] else "support" if support_L else "swing",
            )
            off_R, off_L = adm.tick(mu_top, obs.wrench_sole, modes, phase, self.dt)
        elif self.mode == "open_loop":
            off_R = self._compensation(mu_c_R) if support_R else np.zeros(6)
            off_L = self._compensation(mu_c_L) if support_L else np.zeros(6)
        else:
            off_R = off_L = np.zeros(6)
        T5 = time.perf_counter()

        d_R, d_L = (off_R, off_L) if self._has_offsets else (None, None)
        if self.online:
            side, progress = self.live.swing()
            X_R, X_L = self.command_world.feet(fR, fL, d_R, d_L, side, progress, self.wbc.q[:7], obs.q[:7], touchdown)
        else:
            X_R, X_L = feet_matrices(fR, fL, d_R, d_L)
        com_target = np.array((*ref.com.tolist(), z_c))
        tb = cfg.controller.startup_blend_time
        if self._t_first is None:
            self._t_first = t
        ts = t - self._t_first
        if tb > 0 and ts < tb:
            b = 0.5 * (1.0 + math.cos(math.pi * max(ts, 0.0) / tb))  # 1 → 0
            com_target = com_target + b * (self.com0 - com_target)
        fR_, fL_ = fR.tolist(), fL.tolist()
        yaw_up = mean_yaw(fR_[3], fL_[3])  # mean reference yaw
        q_cmd = self.wbc.step(com_target, X_R, X_L, yaw_ref=yaw_up)
        self._qp_ok = self.wbc.solved
        T6 = time.perf_counter()

        # ---- log: one packed row, its vector signals then its scalars (controller_log)
        e, r, com_predicted = self.wbc.task_summary()
        odo, wbc = self.odometry, self.wbc
        anchors = (*odo.anchor("right"), *odo.anchor("left")) if odo is not None else (*fR_, *fL_)
        integral = self.tracker.integral if self.mode == "closed_loop" else (0.0, 0.0)
        vectors = (
            ref.com, (z_c,), ref.comd, (0.0,), com_target, obs.com, obs.comd, com_predicted, ref.zmp, zmp_cmd,
            dist.zmp, obs.zmp, integral, dist.cop_R, dist.cop_L, obs.cop_world.ravel(), mu_top.ravel(),
            obs.mu.ravel(), off_R, off_L, fR, fL, X_R[:3, 3], X_L[:3, 3], q_cmd, anchors, adm.right.rate,
            adm.left.rate,
        )  # fmt: skip
        (fz_R, fz_L), (ofz_R, ofz_L) = dist.fz.tolist(), obs.fz.tolist()
        e0, e1, e2, _ = e.tolist()
        r0, r1, r2, r3 = r.tolist()
        scalars = (
            t, 0.0 if ref.phase == "dsp" else 1.0, 0.0 if ref.stance == "right" else 1.0, fz_R, fz_L, ofz_R, ofz_L,
            float(support_R), float(support_L), float(obs.contact[0]), float(obs.contact[1]), e0, e1, e2, r0, r1, r2,
            r3, float(wbc.qp_iterations), float(wbc.box_active), obs.weight_right, float(touchdown),
            float(self.live.waiting), tp if cfg.tp_estimator.enabled else math.nan, float(adm.right.clamped),
            float(adm.left.clamped), float(FALLBACK_MODES.index(sup.mode)), float(flags), float(self._qp_ok),
        )  # fmt: skip
        T7 = time.perf_counter()
        times = (
            (T1 - T0) * 1e6, (T2 - T1) * 1e6, (T3 - T2) * 1e6, (T4 - T3) * 1e6, (T5 - T4) * 1e6, (T6 - T5) * 1e6,
            (T7 - T6) * 1e6, (T7 - T0) * 1e6,
        )  # fmt: skip
        self._log.append(vectors, scalars + times)
        return q_cmd
