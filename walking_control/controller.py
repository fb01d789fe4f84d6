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
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from walking_control.admittance import AdmittanceController, wrench_from_mu
from walking_control.config import MODES, ControllerConfig
from walking_control.distribution import ForceDistributor
from walking_control.observer import Observer
from walking_control.odometry import Landing, LegOdometry
from walking_control.online_wpg import OnlinePattern
from walking_control.safety import FLAGS, MODES as FALLBACK_MODES, SensorGuard, Supervisor
from walking_control.sensors import SensorReadings
from walking_control.tp_estimator import TpEstimator
from walking_control.wbc import WholeBodyQP, mean_yaw, rot_z
from walking_control.wpg import FootstepPlan, WalkingPattern
from walking_control.zmp_com import ZmpComTracker

__all__ = ["Controller", "LOG_KEYS", "BLOCKS"]

BLOCKS = ("safety", "observer_wpg", "zmp_com", "distribution", "admittance", "wbc", "log")

#: name -> row shape (per tick) of the logged signals
LOG_KEYS = {
    "t": (),
    "phase": (),            # "dsp" / "ssp"
    "stance": (),           # "right" / "left"
    "com_ref": (3,), "comd_ref": (3,), "com_target": (3,),
    "com_meas": (3,), "comd_meas": (3,), "com_cmd": (3,),
    "zmp_ref": (2,), "zmp_cmd": (2,), "zmp_dist": (2,), "zmp_meas": (2,), "zmp_integral": (2,),
    "fz_ref_right": (), "fz_ref_left": (), "fz_meas_right": (), "fz_meas_left": (),
    "cop_ref_right": (2,), "cop_ref_left": (2,), "cop_meas_right": (2,), "cop_meas_left": (2,),
    "mu_ref_right": (6,), "mu_ref_left": (6,), "mu_meas_right": (6,), "mu_meas_left": (6,),
    "offset_right": (6,), "offset_left": (6,),
    "contact_ref_right": (), "contact_ref_left": (),
    "contact_meas_right": (), "contact_meas_left": (),
    "foot_ref_right": (4,), "foot_ref_left": (4,),
    "foot_target_right": (3,), "foot_target_left": (3,),
    "qp_com_err": (), "qp_right_err": (), "qp_left_err": (),
    "qp_res_com": (), "qp_res_right": (), "qp_res_left": (), "qp_res_upright": (),
    "qp_iter": (),
    "q_cmd": (34,),
    "anchor_weight_right": (),
    "anchor_right": (4,), "anchor_left": (4,),   # odometry anchors (x, y, z, yaw)
    "touchdown": (),        # 0 none, 1 right, 2 left landed this tick
    "waiting": (),          # 1 while a swing foot looks for the ground
    "tp_est": (),           # online T_p estimate (s)
    "adm_rate_right": (6,), "adm_rate_left": (6,),
    "adm_clamp_right": (), "adm_clamp_left": (),  # FootAdmittance.clamped bit masks
    "mode_code": (),        # index in walking_control.safety.MODES
    "sensor_flags": (),     # walking_control.safety.FLAGS mask of the bridged channels
    "qp_status": (),        # 1 if ProxSuite solved the whole-body QP, else 0 (command held)
    **{f"time_{b}_us": () for b in BLOCKS},
    "time_step_us": (),
}
#: string signals, stored as codes in the packed buffer
_STR_CODES = {"phase": ("dsp", "ssp"), "stance": ("right", "left")}
_LAYOUT = {}
_w = 0
for _k, _shape in LOG_KEYS.items():
    _size = int(np.prod(_shape)) if _shape else 1
    _LAYOUT[_k] = (_w, _w + _size, _shape)
    _w += _size
_ROW = _w
del _k, _shape, _size, _w


def _quintic_s(tau) -> float:
    """10τ³ − 15τ⁴ + 6τ⁵ clamped to [0, 1]."""
    if tau is None or tau <= 0.0:
        return 0.0
    if tau >= 1.0:
        return 1.0
    return tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)


def _foot_target(pin, foot, offset):
    """Sole-frame target: reference (x, y, z, yaw) composed with a sole-frame offset
    δ = [p, θ] (m, rad): X = (R_z(yaw), p_ref) · (exp(θ), p), i.e. p_W = p_ref + R_z(yaw) p,
    R_W = R_z(yaw) exp(θ). ``pin``: the pinocchio module; returns a ``pinocchio.SE3``."""
    X = pin.SE3(rot_z(foot[3]), np.asarray(foot[:3], dtype=float))
    if offset is None:
        return X
    offset = np.asarray(offset, dtype=float)
    return X * pin.SE3(pin.exp3(offset[3:]), offset[:3])


class Controller:
    """The paper's stabilizer around a whole-body QP (see module docstring).

    plan: ``walking_control.wpg.FootstepPlan`` (or an already generated
    ``WalkingPattern``); sole: ``sole_fem.model.SoleModel``; mode: one of ``MODES``;
    config: ``ControllerConfig``; model: Pinocchio model (default: the HRP-4-class one).
    """

    def __init__(self, plan, sole, mode: str = "closed_loop", config: ControllerConfig | None = None,
                 model=None):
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
            raise ValueError(f"distribution.mass = {cfg.distribution.mass} kg but the robot model "
                             f"weighs {mass:.3f} kg")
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
            raise ValueError(f"the plan's COM height {self.plan.com_height} m differs from "
                             f"zmp_com.com_height = {cfg.zmp_com.com_height} m")
        if abs(self.pattern.dt - cfg.controller.dt) > 1e-12:
            raise ValueError(f"the pattern is sampled at {self.pattern.dt} s, the controller runs at "
                             f"{cfg.controller.dt} s")
        fc = self.pattern.final_com
        self.final_com_ref = np.array([fc[0], fc[1], self.plan.com_height])
        self.dt = cfg.controller.dt
        self.h_sole = float(cfg.observer.sole_thickness)
        if abs(self.h_sole - float(sole.thickness)) > 1e-9:
            raise ValueError(f"observer.sole_thickness = {self.h_sole} m differs from the sole "
                             f"model's thickness {sole.thickness} m")

        table = load_robot_table()
        q_hs = half_sitting_q(self.model, table)
        self._reach_setup(q_hs)
        # start-up: half-sitting, placed on the plan's initial stance (midpoint, mean yaw)
        r0, l0 = self.plan.initial_right, self.plan.initial_left
        X0 = pin.SE3(rot_z(mean_yaw(r0[2], l0[2])),
                     np.array([0.5 * (r0[0] + l0[0]), 0.5 * (r0[1] + l0[1]), 0.0]))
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
        self.odometry = (LegOdometry(cfg.odometry, self.plan.initial_right, self.plan.initial_left)
                         if cfg.odometry.anchors == "measured" else None)
        self.tp_estimator = TpEstimator(cfg.tp_estimator, cfg.zmp_com.tp, self.dt)
        self.guard = SensorGuard(self.model, cfg.safety, mass, self.dt, cfg.zmp_com.gravity)
        self.supervisor = Supervisor(cfg.safety, self.dt)
        self._qp_ok = True
        self._contact_prev = (True, True)
        self._pending = None  # a swing not yet felt landing (offline pattern)
        # command-world offsets (online pattern): per foot the SE3 H_i with
        # X_cmd_i = H_i · X_ref_i; held on the ground, interpolated over a swing
        self._H = [pin.SE3.Identity(), pin.SE3.Identity()]
        self._H_identity = [True, True]  # skip the product while H is still the identity
        self._H_liftoff = [pin.SE3.Identity(), pin.SE3.Identity()]
        self._X_cmd = [None, None]
        self._swinging = [False, False]
        self._M = None
        self._m_alpha = 1.0 - math.exp(-self.dt / 0.05)
        self._landed = 0      # footsteps landed so far
        self._landed_segment = None  # the swing segment whose touchdown was handled
        self._contact_odo = (True, True)  # the odometry's contact states at the last tick
        self._t_first = None
        self._SE3 = pin.SE3
        self._pin = pin
        self._n = 0
        self._alloc(max(16, int(math.ceil(self.duration / self.dt)) + 400))

    # ------------------------------------------------------------------ reach
    def _reach_setup(self, q_hs) -> None:
        import pinocchio as pin

        m = self.model
        d = m.createData()
        pin.framesForwardKinematics(m, d, pin.neutral(m))
        P = lambda n: d.oMf[m.getFrameId(n)].translation.copy()
        self._leg_length = {}
        self._ankle_above_sole = {}
        for side, s in (("right", "R"), ("left", "L")):
            hip, knee, ankle = P(f"{s}_HIP_P"), P(f"{s}_KNEE_P"), P(f"{s}_ANKLE_P")
            self._leg_length[side] = float(np.linalg.norm(hip - knee) + np.linalg.norm(knee - ankle))
            self._ankle_above_sole[side] = float(ankle[2] - P(f"{s[0].lower()}_sole")[2])
        pin.framesForwardKinematics(m, d, q_hs)
        com = pin.centerOfMass(m, d, q_hs)
        self._hip_from_com = {side: P(f"{s}_HIP_P") - com for side, s in (("right", "R"), ("left", "L"))}

    def check_reach(self) -> None:
        """Raise ``ValueError`` if the plan asks a leg to reach farther than it can."""
        margin = self.config.controller.reach_margin
        period = self.config.controller.reach_check_period
        n = int(math.ceil(self.duration / period)) + 1
        z_c = self.plan.com_height
        for k in range(n):
            t = min(k * period, self.duration)
            s = self.pattern.sample(t)
            yaw = mean_yaw(s.foot_right[3], s.foot_left[3])
            c, sn = math.cos(yaw), math.sin(yaw)
            com = np.array([s.com[0], s.com[1], z_c])
            for side, foot in (("right", s.foot_right), ("left", s.foot_left)):
                o = self._hip_from_com[side]
                hip = com + np.array([c * o[0] - sn * o[1], sn * o[0] + c * o[1], o[2]])
                ankle = np.array([foot[0], foot[1], foot[2] + self._ankle_above_sole[side]])
                dist = float(np.linalg.norm(hip - ankle))
                reach = self._leg_length[side] - margin
                if dist > reach:
                    raise ValueError(
                        f"the plan is beyond leg reach: at t = {t:.2f} s the {side} ankle would be "
                        f"{dist:.3f} m from its hip, more than thigh + shank - margin = {reach:.3f} m "
                        "(shorten the steps or lower the COM height)")

    # ------------------------------------------------------------------ logging
    def _alloc(self, n: int) -> None:
        self._cap = n
        self._buf = np.full((n, _ROW), np.nan)

    def _grow(self) -> None:
        old = self._buf
        self._alloc(2 * self._cap)
        self._buf[: self._n] = old[: self._n]

    @property
    def log(self) -> dict:
        """Every internal signal, one row per tick (copies; see ``LOG_KEYS``)."""
        buf = self._buf[: self._n]
        out = {}
        for k, (a, b, shape) in _LAYOUT.items():
            col = buf[:, a:b].reshape((self._n,) + shape) if shape else buf[:, a].copy()
            if k in _STR_CODES:
                names = np.array(_STR_CODES[k])
                col = names[col.astype(int)]
            elif k.startswith("contact_"):
                col = col.astype(bool)
            out[k] = col.copy() if shape else col
        return out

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
    def _mu_top(self, mu) -> np.ndarray:
        """Move a target μ's CoP from the ground plane (distribution) to the foam's top
        face (SoleModel/admittance): x_top = x_g + h F_x/F_z, y_top = y_g + h F_y/F_z."""
        out = np.array(mu, dtype=float)
        if out[2] > 1e-9:
            out[3] += self.h_sole * out[0] / out[2]
            out[4] += self.h_sole * out[1] / out[2]
        return out

    def _compensation(self, mu_top) -> np.ndarray:
        """Static sole deformation under the wrench w the sole exerts on the foot:
        δ = −K6⁻¹ w (the foot pushes the plate with −w)."""
        if mu_top[2] <= 1e-9:
            return np.zeros(6)
        return -(self._K6_inv @ wrench_from_mu(mu_top))

    # ------------------------------------------------------------------ the tick
    def _command_world(self, X_R, X_L, ref, obs, touchdown: int):
        """Whole-body targets of the feet in the command world (online pattern).

        The robot is position controlled: the whole-body QP integrates its own commanded
        configuration, whose stance foot is where the *command* put it (its reference and
        its admittance offset), not where the foot really is. Each foot's target is
        X_cmd_i = H_i · X_ref_i: on the ground H_i is held — set at touchdown so that
        the landed foot's command does not jump (H = X_cmd(before) · X_ref(anchor)⁻¹);
        over a swing it moves (quintic in the swing's progress) from its value at
        lift-off to the offset of the command against the estimate at the body,
        M = B_cmd · B_act⁻¹ (the QP's commanded floating base against the observer's,
        low-passed over 50 ms), so that the swing leg — which follows its command —
        puts the foot at its planned *world* pose relative to where the body really is
        (``odometry.swing_target = "body"``; "world" ends the swing at H = identity)."""
        pin = self._pin
        X = [X_R, X_L]
        side, progress = self.live.swing()
        if side is not None and self.config.odometry.swing_target == "body":
            # command world against the estimated world at the body: M = B_cmd · B_act⁻¹,
            # low-passed over the swing (the IMU's orientation noise would shake the foot)
            B_cmd = pin.XYZQUATToSE3(self.wbc.q[:7])
            B_act = pin.XYZQUATToSE3(obs.q[:7])
            M_now = B_cmd * B_act.inverse()
            self._M = (M_now if self._M is None
                       else self._M * pin.exp6(self._m_alpha * pin.log6(self._M.inverse() * M_now)))
        else:
            self._M = None  # restarts at the next lift-off
        for i, name in enumerate(("right", "left")):
            swinging = side == name
            if touchdown == i + 1 and self._X_cmd[i] is not None:
                self._H[i] = self._X_cmd[i] * X[i].inverse()
                self._H_identity[i] = False
            if swinging and not self._swinging[i]:
                self._H_liftoff[i] = self._H[i]
            self._swinging[i] = swinging
            if swinging:
                M = self._M if self._M is not None else pin.SE3.Identity()
                s = _quintic_s(progress)
                H0 = self._H_liftoff[i]
                self._H[i] = H0 * pin.exp6(s * pin.log6(H0.inverse() * M))
                self._H_identity[i] = False
            if not self._H_identity[i]:
                X[i] = self._H[i] * X[i]
        self._X_cmd = [X[0], X[1]]
        return X[0], X[1]

    def _planned_touchdown(self, k: int) -> float:
        """Planned landing time of footstep k on the plan's clock (s)."""
        p = self.plan
        return p.initial_hold + p.initial_dsp + (k + 1) * p.ssp + k * p.dsp

    def _feet_now(self) -> dict:
        """side -> (x, y, z, yaw) of both anchors (measured), for the pattern."""
        return {"right": self.odometry.anchor("right"), "left": self.odometry.anchor("left")}

    def _observe(self, sensors: SensorReadings, t: float, degraded: bool):
        """Observer + leg odometry + (online) pattern for this tick: (obs, ref, touchdown code)."""
        live, odo = self.live, self.odometry
        if odo is None:  # the paper: each foot anchored at its reference
            ref = live.sample(t)
            return self.observer.update(sensors, ref.foot_right[:3], ref.foot_left[:3]), ref, 0
        fzR, fzL = self.observer.foot_forces(sensors.ft_right, sensors.ft_left)
        contact = odo.contact(fzR, fzL)
        side, progress = live.swing(t)
        if side is not None and live.segment is self._landed_segment:
            side = progress = None  # this swing has landed already (the plan's clock runs on)
        forced = live.wait_expired(t)
        # online, a swing ends at its detected touchdown; on the plan's clock the foot moves
        # on to its planned end, so it is anchored where it is when the swing ends (below)
        lands = self.online and side is not None and (odo.touchdown(side, side, progress) or forced
                                                      or (degraded and progress >= 1.0))
        if side is None and self._pending is not None:
            # the plan's clock (offline pattern) ended the swing before the foot was felt:
            # anchor it now, where the kinematics put it
            side, lands, forced = self._pending, True, True
        self._pending = side if (side is not None and not lands) else None
        # on the plan's clock, a foot on the ground that lost its contact and found it again
        # (it bounced, or was lifted while lightly loaded) is anchored anew where it came
        # down. Not with the online pattern: measured on gravel, it halves the observer's
        # error but lands the next footsteps 1.8 cm off the plan instead of 0.6 cm (the
        # held command and the moved anchor disagree; docs/stabilizer.md §1)
        onset = [c and not p for c, p in zip(contact, self._contact_odo)]
        self._contact_odo = contact
        relocate = None
        if lands:
            relocate = 0 if side == "right" else 1
        elif not self.online:
            for i, name in enumerate(("right", "left")):
                if onset[i] and name != side and not onset[1 - i] and contact[1 - i]:
                    relocate = i
        aR, aL = odo.anchors
        anchored = (side != "right" or lands, side != "left" or lands)
        obs = self.observer.update(sensors, aR, aL, relocate, anchored)
        if relocate is not None:
            i = relocate
            rel = obs.R_sole[1 - i].T @ obs.R_sole[i]
            yaw = odo.anchor(("right", "left")[1 - i])[3] + math.atan2(rel[1, 0], rel[0, 0])
            odo.set_anchor(("right", "left")[i],
                           (*obs.anchors[i].tolist(), (yaw + math.pi) % (2.0 * math.pi) - math.pi))
        code = 0
        if lands:
            pose = odo.anchor(side)
            if self.online:
                ev = live.touchdown(t, side, self._feet_now(), obs.com, obs.comd, forced=forced)
                k, timing, delay = ev["step"], ev["timing"], ev["delay_s"]
            else:
                k = self._landed
                planned_t = self._planned_touchdown(k)
                delay = t - planned_t
                timing = "early" if delay < -0.5 * self.dt else ("late" if delay > 0.5 * self.dt else "on_time")
            self._landed += 1
            self._landed_segment = live.segment
            step = self.plan.steps[k] if k < len(self.plan.steps) else None
            if step is not None:
                odo.record(Landing(side, t, k, pose, step.pose, timing, delay))
            code = 1 if side == "right" else 2
        return obs, live.sample(t), code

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
            feet = self._feet_now() if self.odometry is not None else None
            if feet is None:
                seg = self.live.segment
                feet = {s_: (seg.feet[s_][0], seg.feet[s_][1], 0.0, seg.feet[s_][2]) for s_ in ("right", "left")}
            self.live.stop(t, feet)
        T1 = time.perf_counter()

        obs, ref, touchdown = self._observe(sensors, t, degraded)
        z_c = ref.com_height
        fR, fL = ref.foot_right, ref.foot_left
        T2 = time.perf_counter()

        closed = self.mode == "closed_loop" and not degraded
        if closed:
            zmp_cmd = self.tracker.update(ref.com, ref.comd, ref.zmp, obs.com[:2], obs.comd[:2],
                                          obs.zmp, self.dt)
            com_for_force = obs.com[:2]
        else:
            if self.mode == "closed_loop":
                self.tracker.reset()
            zmp_cmd = ref.zmp
            com_for_force = ref.com
        T3 = time.perf_counter()

        pose_R, pose_L = ref.pose("right"), ref.pose("left")
        dist = self.distributor.distribute(zmp_cmd, com_for_force, ref.phase, ref.stance, pose_R, pose_L)
        mu_c_R, mu_c_L = self._mu_top(dist.mu_R), self._mu_top(dist.mu_L)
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
            feet = ((adm.right, mu_c_R, obs.wrench_sole[0], support_R, FLAGS["ft_right"]),
                    (adm.left, mu_c_L, obs.wrench_sole[1], support_L, FLAGS["ft_left"]))
            offs = []
            for foot, mu_c, wrench, support, bit in feet:
                if degraded:  # rigid tracking: the offsets leak back to the references
                    offs.append(foot.update(mu_c, wrench, False, phase, self.dt))
                elif flags & bit:  # the F/T reading is bridged: hold the offset
                    offs.append(foot.hold())
                else:
                    offs.append(foot.update(mu_c, wrench, support, phase, self.dt))
            off_R, off_L = offs
        elif self.mode == "open_loop":
            off_R = self._compensation(mu_c_R) if support_R else np.zeros(6)
            off_L = self._compensation(mu_c_L) if support_L else np.zeros(6)
        else:
            off_R = off_L = np.zeros(6)
        T5 = time.perf_counter()

        X_R = _foot_target(self._pin, fR, off_R if self._has_offsets else None)
        X_L = _foot_target(self._pin, fL, off_L if self._has_offsets else None)
        if self.online:
            X_R, X_L = self._command_world(X_R, X_L, ref, obs, touchdown)
        p_R, p_L = X_R.translation.tolist(), X_L.translation.tolist()
        com_target = np.array([ref.com[0], ref.com[1], z_c])
        tb = cfg.controller.startup_blend_time
        if self._t_first is None:
            self._t_first = t
        ts = t - self._t_first
        if tb > 0 and ts < tb:
            b = 0.5 * (1.0 + math.cos(math.pi * max(ts, 0.0) / tb))  # 1 → 0
            com_target = com_target + b * (self.com0 - com_target)
        yaw_up = mean_yaw(float(fR[3]), float(fL[3]))  # mean reference yaw
        q_cmd = self.wbc.step(com_target, X_R, X_L, yaw_ref=yaw_up)
        self._qp_ok = self.wbc.solved
        T6 = time.perf_counter()

        # ---- log: one packed row, in LOG_KEYS order
        if self._n >= self._cap:
            self._grow()
        r = self.wbc.residual_vector()
        e = self.wbc.error_vector()
        row = [t, 0.0 if ref.phase == "dsp" else 1.0, 0.0 if ref.stance == "right" else 1.0]
        row += ref.com.tolist()
        row.append(z_c)
        row += ref.comd.tolist()
        row.append(0.0)
        row += com_target.tolist()
        row += obs.com.tolist()
        row += obs.comd.tolist()
        row += self.wbc.com_predicted.tolist()
        row += ref.zmp.tolist()
        row += zmp_cmd.tolist()
        row += dist.zmp.tolist()
        row += obs.zmp.tolist()
        row += self.tracker.integral.tolist() if self.mode == "closed_loop" else [0.0, 0.0]
        row += dist.fz.tolist()
        row += obs.fz.tolist()
        row += dist.cop_R.tolist()
        row += dist.cop_L.tolist()
        row += obs.cop_world.ravel().tolist()
        row += mu_c_R.tolist()
        row += mu_c_L.tolist()
        row += obs.mu.ravel().tolist()
        row += off_R.tolist()
        row += off_L.tolist()
        row += [float(support_R), float(support_L), float(obs.contact[0]), float(obs.contact[1])]
        row += fR.tolist()
        row += fL.tolist()
        row += p_R
        row += p_L
        row += e[:3].tolist()
        row += r.tolist()
        row.append(float(self.wbc.qp_iterations))
        row += q_cmd.tolist()
        row.append(obs.weight_right)
        if self.odometry is not None:
            row += list(self.odometry.anchor("right")) + list(self.odometry.anchor("left"))
        else:
            row += [fR[0], fR[1], fR[2], fR[3], fL[0], fL[1], fL[2], fL[3]]
        row += [float(touchdown), float(self.live.waiting),
                tp if cfg.tp_estimator.enabled else math.nan]
        row += adm.right.rate.tolist() + adm.left.rate.tolist()
        row += [float(adm.right.clamped), float(adm.left.clamped)]
        row += [float(FALLBACK_MODES.index(sup.mode)), float(flags), float(self._qp_ok)]
        T7 = time.perf_counter()
        row += [(T1 - T0) * 1e6, (T2 - T1) * 1e6, (T3 - T2) * 1e6, (T4 - T3) * 1e6,
                (T5 - T4) * 1e6, (T6 - T5) * 1e6, (T7 - T6) * 1e6, (T7 - T0) * 1e6]
        self._buf[self._n] = row
        self._n += 1
        return q_cmd
