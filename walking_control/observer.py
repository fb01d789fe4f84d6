"""State observer: COM, COM velocity, measured ZMP and per-foot CoP (paper §VI-A).

Inputs are only the ``SensorReadings`` of one tick (joint encoders, pelvis IMU, the two
ankle force/torque sensors) and the *anchor* of each foot: the world position of its
sole frame where the controller believes the foot rests (its planned footstep; the
contact is assumed not to translate).

Floating base. The pelvis orientation is the IMU's, ``R_W_pelvis = R_W_imu R_imu_pelvis``
(``R_imu_pelvis`` from the model's ``pelvis_imu`` frame). Its position is chosen so that
the sole frames sit at their anchors: with the base at the origin, forward kinematics of
the encoder angles gives each sole's offset ``o_i``, and each foot alone would put the
base at ``b_i = a_i − o_i``. The estimate is the blend ``b = w_R b_R + (1 − w_R) b_L``
with ``w_R = F_z,R / (F_z,R + F_z,L)`` the measured share of the weight on the right foot
(rule for double support: "the foot the weight is on, in proportion"). In single support
this is the stance foot (the swing foot carries no force), and since the vertical forces
move continuously from one foot to the other the anchor never jumps at a contact switch.
When both feet are unloaded (``F_z,R + F_z,L`` below ``2 · contact_fz_min``) the last
weight is kept.

COM velocity (``velocity_source``). ``"kinematic"`` (default): from the joint-velocity
encoders and the gyro, with the same anchors held still:
``ċ_raw = ω × (c − p_a) + (J_c − J_a) q̇_j``, where ω = R_W_imu ω_imu is the pelvis angular
velocity in W, p_a = w p_R + (1 − w) p_L the weighted anchor point and J_c, J_a the
joint columns of the COM and anchor-sole translation Jacobians (world axes; the products
J q̇_j come from one velocity pass of Pinocchio with the base at rest). This avoids
differentiating the IMU *orientation*, whose noise (1 mrad ≈ 0.8 mm of COM per tick)
becomes ~0.2 m/s once differentiated. ``"difference"``: backward difference of the COM
estimate. Either is then low-passed, ``v ← v + α (v_raw − v)``,
``α = 1 − exp(−2π f_c dt)`` with cutoff ``f_c = velocity_cutoff_hz`` (default 10 Hz,
well above the walking's ~0.5 Hz content and below the 100 Hz Nyquist rate of the
200 Hz loop). At the first tick the filter starts at the raw value (kinematic) or 0
(difference).

Wrenches. ``ft_*`` is the wrench the foot receives at the ankle F/T-sensor origin in the
sensor frame. It is moved to the sole frame (rigid transform from the model, 0.093 m
down the foot): ``f_s = R_s_ft f``, ``τ_s = R_s_ft τ + p_s_ft × f_s``. From it

- ``mu`` (per foot): ``[F_x, F_y, F_z, x_CoP, y_CoP, Γ_z]`` in the sole frame, CoP in the
  sole frame's z = 0 plane (the foam's top face, where ``SoleModel`` defines μ), Γ_z the
  vertical moment at the CoP — the admittance's measured μ;
- ``cop_world`` (per foot): the CoP on the ground plane, taken as the foam's bottom face,
  ``sole_thickness`` below the sole frame (its resting thickness; the compression, a
  fraction of a millimetre at nominal load, is neglected), expressed in W;
- ``zmp``: the ZMP of the sum of both feet's contact wrenches on the horizontal plane at
  the force-weighted height of the two ground CoPs, world x, y. Moments are taken at the
  force-weighted CoP midpoint, never at the world origin.

A foot whose F_z is below ``contact_fz_min`` (N) is "not in contact": its CoP is reported
at the sole centre and its μ has zero force. If neither foot is in contact the ZMP keeps
its last value (and ``zmp_valid`` is False).

Non-finite or malformed sensor values raise ``ValueError`` (``SensorReadings.validate``);
nothing non-finite ever leaves the observer.
"""

from __future__ import annotations

import math

import numpy as np

from walking_control.observation import Observation, ObserverConfig
from walking_control.observer_kernels import PARAMS, ROW, STATE, estimate, foot_forces, prepare
from walking_control.sensors import SensorReadings

__all__ = ["ObserverConfig", "Observation", "Observer"]

_F8 = np.dtype(np.float64)
#: ``Observation.contact`` by the estimate kernel's code 2 c_R + c_L (read-only, shared)
_CONTACTS = tuple(np.array(c) for c in ((False, False), (False, True), (True, False), (True, True)))
for _c in _CONTACTS:
    _c.flags.writeable = False


class Observer:
    """COM / ZMP / CoP observer on a Pinocchio model (see module docstring)."""

    def __init__(self, model, config: ObserverConfig | None = None, sole_K6=None):
        import pinocchio as pin

        self._pin = pin
        self.config = config or ObserverConfig()
        self.model = model
        self.data = model.createData()
        self.nj = model.nv - 6
        self._nq = model.nq
        for name in ("r_sole", "l_sole", "r_ankle_ft", "l_ankle_ft", "pelvis_imu"):
            if not model.existFrame(name):
                raise ValueError(f"the observer needs frame {name!r} in the Pinocchio model")
        self._fs = (model.getFrameId("r_sole"), model.getFrameId("l_sole"))
        fimu = model.frames[model.getFrameId("pelvis_imu")]
        if fimu.parentJoint != 1:
            raise ValueError("the pelvis_imu frame must be attached to the floating base")
        self._R_imu_base = fimu.placement.rotation.T.copy()
        # sensor → sole rigid transforms (both frames on the foot body)
        self._X_s_ft = []
        for s, f in (("r_sole", "r_ankle_ft"), ("l_sole", "l_ankle_ft")):
            Fs, Ff = model.frames[model.getFrameId(s)], model.frames[model.getFrameId(f)]
            if Fs.parentJoint != Ff.parentJoint:
                raise ValueError(f"{s} and {f} must be on the same body")
            X = Fs.placement.actInv(Ff.placement)
            self._X_s_ft.append((X.rotation.copy(), X.translation.copy()))
        self._X_ft = np.ascontiguousarray([np.column_stack(X) for X in self._X_s_ft])  # (2, 3, 4)
        self._imu_is_base = bool(np.allclose(self._R_imu_base, np.eye(3), atol=0.0, rtol=0.0))
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * self.config.velocity_cutoff_hz * self.config.dt)
        self._kinematic_velocity = self.config.velocity_source == "kinematic"
        self._use_compliance = bool(self.config.sole_deflection and sole_K6 is not None)
        self._compliance = np.zeros((3, 6))
        if self._use_compliance:  # δ_p = −(K6⁻¹ w)[:3], rows of 6
            self._compliance = np.ascontiguousarray(-np.linalg.inv(np.asarray(sole_K6, dtype=float))[:3])
        self._v = np.zeros(model.nv)  # the velocity pass: base at rest, joints at q̇_j
        self._no_vector = np.zeros(3)
        # the estimate kernel's constants (``observer_kernels.PARAMS``)
        cfg = self.config
        self._params = np.concatenate(
            [
                [float(self._use_compliance), float(self._kinematic_velocity)],
                [cfg.contact_fz_min, cfg.sole_thickness, self._alpha],
                self._compliance.ravel(),
            ]
        )
        assert self._params.shape == (PARAMS,)
        self._nbuf = ROW + model.nq  # a tick's row, then its configuration
        # views of ``data``'s COM, COM velocity and sole placements: Pinocchio writes them
        # in place at every tick (its returned copies and the std::vector accessors cost more)
        self._com, self._vcom = self.data.com[0], self.data.vcom[0]
        self._sole_views = tuple((self.data.oMf[f].translation, self.data.oMf[f].rotation) for f in self._fs)
        self._shape_j = (self.nj,)
        self._tick: tuple | None = None  # (t, row) of ``read``, until ``estimate``
        # the kernels' state (``observer_kernels.STATE``): the velocity filter [started, COM
        # velocity, COM], then the pelvis angular velocity of the tick (world)
        self._state = np.zeros(STATE)
        # what ``estimate`` reads at every tick, in one tuple
        self._tick_fixed = (
            model,
            self.data,
            *self._fs,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
            *self._sole_views[0],
            *self._sole_views[1],
            self._com,
            self._vcom,
            self._params,
            self._state,
        )
        self.reset()

    def reset(self) -> None:
        """Forget the filter state (next tick starts at rest)."""
        self._t_prev: float | None = None
        self._state[:] = 0.0
        self._comd = np.zeros(3)
        self._w_right = 0.5
        self._zmp: np.ndarray | None = None
        self._tick = None

    # ------------------------------------------------------------------ wrenches
    def foot_forces(self, ft_right, ft_left) -> tuple:
        """(F_z right, F_z left) (N): the normal forces of two ankle F/T readings in the
        sole frames (what decides contact)."""
        ftR, ftL = ft_right, ft_left
        if not (type(ftR) is np.ndarray and type(ftL) is np.ndarray and ftR.dtype == ftL.dtype == _F8):
            ftR, ftL = np.asarray(ft_right, dtype=float), np.asarray(ft_left, dtype=float)
        if ftR.shape != (6,) or ftL.shape != (6,):
            raise ValueError(f"F/T readings must be (6,) wrenches, got shapes {ftR.shape} and {ftL.shape}")
        return foot_forces(self._X_ft, ftR, ftL)

    def _readings(self, sensors: SensorReadings) -> tuple:
        """The readings as float arrays of the right shapes (finiteness is tested by
        ``observer_kernels.prepare``); on any problem the full validation runs and raises
        its detailed ``ValueError``. Float64 arrays (what ``SensorGuard`` passes on) are
        taken as they are."""
        q, R, ftR, ftL = sensors.q, sensors.imu_rotation, sensors.ft_right, sensors.ft_left
        dq, gyro = sensors.dq, sensors.imu_gyro
        nd, f8, sj = np.ndarray, _F8, self._shape_j
        if not (
            type(q) is nd
            and type(R) is nd
            and type(ftR) is nd
            and type(ftL) is nd
            and type(dq) is nd
            and type(gyro) is nd
            and q.dtype is f8
            and R.dtype is f8
            and ftR.dtype is f8
            and ftL.dtype is f8
            and dq.dtype is f8
            and gyro.dtype is f8
        ):
            try:
                q = np.asarray(q, dtype=float)
                R = np.asarray(R, dtype=float)
                ftR = np.asarray(ftR, dtype=float)
                ftL = np.asarray(ftL, dtype=float)
                dq = np.asarray(dq, dtype=float)
                gyro = np.asarray(gyro, dtype=float)
            except (TypeError, ValueError):
                self._invalid(sensors)
        try:
            ok = (
                q.shape == sj
                and R.shape == (3, 3)
                and ftR.shape == (6,)
                and ftL.shape == (6,)
                and dq.shape == sj
                and gyro.shape == (3,)
                and math.isfinite(sensors.t)
            )
        except (TypeError, ValueError):
            ok = False
        if not ok:
            self._invalid(sensors)
        return q, R, ftR, ftL, dq, gyro

    def _invalid(self, sensors: SensorReadings) -> None:
        """Raise the detailed ``ValueError`` of readings that failed the fast checks."""
        sensors.validate(self.nj)  # raises with the field and index
        raise ValueError("malformed sensor readings")  # pragma: no cover

    def read(self, sensors: SensorReadings, checked: bool = False) -> tuple:
        """Start a tick: validate the readings (``ValueError`` if malformed or not finite)
        and compute what needs no anchor (the sole-frame wrenches, the base orientation,
        the pelvis angular velocity). Returns (F_z right, F_z left) (N), the normal forces
        in the sole frames (what decides contact, as ``foot_forces``); ``estimate`` then
        completes the tick. checked: the readings are ``SensorGuard.check``'s (float64
        arrays of the right shapes, a finite t): their types and shapes are not tested
        again (their finiteness still is)."""
        self._tick = None
        if checked:
            qj, R_W_imu, ftR, ftL = sensors.q, sensors.imu_rotation, sensors.ft_right, sensors.ft_left
            dq_j, gyro = sensors.dq, sensors.imu_gyro
        else:
            qj, R_W_imu, ftR, ftL, dq_j, gyro = self._readings(sensors)
        row = np.empty(self._nbuf)  # this tick's estimates (``observer_kernels.SLOTS``), then q
        R_W_base = R_W_imu if self._imu_is_base else R_W_imu @ self._R_imu_base
        code, fzR, fzL = prepare(row, qj, R_W_imu, R_W_base, ftR, ftL, dq_j, gyro, self._X_ft, self._state, self._v)
        if code:
            self._invalid(sensors)
        self._tick = (float(sensors.t), row)
        return fzR, fzL

    def update(
        self,
        sensors: SensorReadings,
        anchor_right,
        anchor_left,
        relocate: int | None = None,
        anchored=(True, True),
        checked: bool = False,
    ) -> Observation:
        """Estimate the state at this tick: ``read(sensors, checked)``, then
        ``estimate(anchor_right, anchor_left, relocate, anchored)``."""
        self.read(sensors, checked)
        return self.estimate(anchor_right, anchor_left, relocate, anchored)

    def estimate(self, anchor_right, anchor_left, relocate: int | None = None, anchored=(True, True)) -> Observation:
        """Complete the tick of the last ``read`` (once; ``RuntimeError`` without one).

        anchor_right / anchor_left: (3,) world positions (m) of the sole frames of the feet
        as planned/last known. relocate: None, or 0 (right) / 1 (left): that foot's anchor
        is re-derived this tick through the other foot's anchor and the kinematics,
        ``a_i = a_j + (o_i − o_j)`` (leg odometry at touchdown, ``walking_control.odometry``);
        the anchors used are returned in ``Observation.anchors``. anchored: (right, left)
        whether each foot's anchor holds (False for a swing foot not landed yet: it gets no
        weight, whatever its F_z).
        """
        tick = self._tick
        if tick is None:
            raise RuntimeError("Observer.estimate completes a tick: call read(sensors) first")
        aR, aL = anchor_right, anchor_left
        if not (type(aR) is np.ndarray and type(aL) is np.ndarray and aR.dtype is _F8 and aL.dtype is _F8):
            aR = np.asarray(anchor_right, dtype=float)
            aL = np.asarray(anchor_left, dtype=float)
        if aR.shape != (3,) or aL.shape != (3,):
            raise ValueError("observer anchors must be finite (3,) world positions in m")
        self._tick = None
        t, row = tick
        q = row[ROW:]
        pin = self._pin
        cfg = self.config
        model, data, fR, fL, LWA, oR, RR, oL, RL, com0, vcom, params, state = self._tick_fixed
        anchored_R, anchored_L = bool(anchored[0]), bool(anchored[1])

        # --- kinematics with the base at the origin, IMU orientation (Pinocchio writes
        # the COM, its velocity and the sole placements into the views of ``__init__``)
        kinematic = self._kinematic_velocity
        if kinematic:  # J q̇_j of the COM and the soles: one velocity pass, base at rest
            pin.centerOfMass(model, data, q, self._v, False)  # the joint velocities of ``read``
            # a foot that is certain to get no weight (the other one alone is anchored)
            # needs no velocity: its slot gets the other foot's (times a zero weight)
            if anchored_R == anchored_L:
                vR = pin.getFrameVelocity(model, data, fR, LWA).linear
                vL = pin.getFrameVelocity(model, data, fL, LWA).linear
            else:
                vR = vL = pin.getFrameVelocity(model, data, fR if anchored_R else fL, LWA).linear
        else:
            pin.centerOfMass(model, data, q, False)
            vR = vL = self._no_vector
        pin.updateFramePlacement(model, data, fR)
        pin.updateFramePlacement(model, data, fL)
        dt = cfg.dt
        if self._t_prev is not None and not kinematic:
            dt = t - self._t_prev
            if not dt > 0:
                dt = cfg.dt
        code, w, contact, zmp_valid = estimate(
            row,
            oR,
            RR,
            oL,
            RL,
            com0,
            vcom,
            vR,
            vL,
            aR,
            aL,
            params,
            state,
            -1 if relocate is None else int(relocate),
            anchored_R,
            anchored_L,
            self._w_right,
            dt,
        )
        if code:
            raise ValueError("observer anchors must be finite (3,) world positions in m")
        self._w_right = w
        com = row[0:3]
        self._comd = row[72:75]
        self._t_prev = t

        if zmp_valid:
            zmp = row[37:39]
        else:
            zmp = com[:2].copy() if self._zmp is None else self._zmp.copy()
        self._zmp = zmp

        # positional, in the fields' order (quicker than by keyword)
        return Observation(
            t,
            q,
            com,
            self._comd,
            zmp,
            zmp_valid,
            row[75:77],  # fz
            _CONTACTS[contact],
            row[21:33].reshape(2, 6),  # mu
            row[33:37].reshape(2, 2),  # cop_world
            row[42:54].reshape(2, 6),  # wrench_sole
            w,  # weight_right
            row,
        )
