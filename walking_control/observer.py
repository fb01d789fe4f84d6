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
joint columns of the COM and anchor-sole translation Jacobians (world axes). This avoids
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
from dataclasses import dataclass

import numpy as np

from walking_control.sensors import SensorReadings

__all__ = ["ObserverConfig", "Observation", "Observer"]


@dataclass
class ObserverConfig:
    """Observer settings.

    dt: nominal tick (s), used when the sensor clock does not advance.
    velocity_cutoff_hz: cutoff of the COM-velocity low-pass (Hz).
    velocity_source: "kinematic" (encoders' q̇ + gyro) or "difference" (of the COM).
    contact_fz_min: vertical force below which a foot is not in contact (N).
    sole_thickness: resting foam thickness between sole frame and ground (m).
    sole_deflection: True — an anchor is the foot's *unloaded* rest position and the
        loaded sole frame sits at a_i + R_i δ_i, δ_i = −(K6⁻¹ w_i)[:3] the foam's
        deflection under the measured wrench (needs the sole's K6, ``Observer(...,
        sole_K6=...)``); False — the paper: the sole frame sits at its anchor.
    """

    dt: float = 0.005
    velocity_cutoff_hz: float = 10.0
    velocity_source: str = "kinematic"
    contact_fz_min: float = 10.0
    sole_thickness: float = 0.02
    sole_deflection: bool = True

    def validate(self) -> None:
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"observer.dt must be a positive time step in s, got {self.dt!r}")
        if not (math.isfinite(self.velocity_cutoff_hz) and self.velocity_cutoff_hz > 0):
            raise ValueError("observer.velocity_cutoff_hz must be a positive frequency in Hz, "
                             f"got {self.velocity_cutoff_hz!r}")
        if self.velocity_source not in ("kinematic", "difference"):
            raise ValueError("observer.velocity_source must be 'kinematic' or 'difference', "
                             f"got {self.velocity_source!r}")
        if not (math.isfinite(self.contact_fz_min) and self.contact_fz_min > 0):
            raise ValueError(f"observer.contact_fz_min must be a positive force in N, "
                             f"got {self.contact_fz_min!r}")
        if not (math.isfinite(self.sole_thickness) and self.sole_thickness >= 0):
            raise ValueError(f"observer.sole_thickness must be >= 0 m, got {self.sole_thickness!r}")


@dataclass
class Observation:
    """What the observer estimated at one tick (world frame W unless stated; m, m/s, N).

    Per-foot arrays are ordered (right, left).
    """

    t: float
    q: np.ndarray            # (nq,) estimated configuration (anchored floating base)
    com: np.ndarray          # (3,)
    comd: np.ndarray         # (3,) low-passed
    comd_raw: np.ndarray     # (3,) before the low-pass
    zmp: np.ndarray          # (2,) x, y on the ground plane
    zmp_valid: bool
    fz: np.ndarray           # (2,) vertical force in each sole frame
    contact: np.ndarray      # (2,) bool
    mu: np.ndarray           # (2, 6) [F, x_CoP, y_CoP, Γ_z] in each sole frame
    cop_world: np.ndarray    # (2, 2) ground CoP x, y in W
    wrench_sole: np.ndarray  # (2, 6) [f, τ] at each sole-frame origin, sole frame (N, N·m)
    p_sole: np.ndarray       # (2, 3) sole-frame origins in W
    R_sole: np.ndarray       # (2, 3, 3) sole-frame orientations in W
    weight_right: float      # anchor weight of the right foot in [0, 1]
    anchors: np.ndarray      # (2, 3) the sole anchors used this tick (after ``relocate``)


class Observer:
    """COM / ZMP / CoP observer on a Pinocchio model (see module docstring)."""

    def __init__(self, model, config: ObserverConfig | None = None, sole_K6=None):
        import pinocchio as pin

        self._pin = pin
        self.config = config or ObserverConfig()
        self.config.validate()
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
            self._X_s_ft.append((X.rotation.tolist(), X.translation.tolist()))
        self._imu_is_base = bool(np.allclose(self._R_imu_base, np.eye(3), atol=0.0, rtol=0.0))
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * self.config.velocity_cutoff_hz * self.config.dt)
        self._kinematic_velocity = self.config.velocity_source == "kinematic"
        self._compliance = None
        if self.config.sole_deflection and sole_K6 is not None:
            C = np.linalg.inv(np.asarray(sole_K6, dtype=float))
            self._compliance = (-C[:3]).tolist()  # δ_p = −(K6⁻¹ w)[:3], rows of 6
        self.reset()

    def reset(self) -> None:
        """Forget the filter state (next tick starts at rest)."""
        self._t_prev = None
        self._com_prev = None
        self._comd = np.zeros(3)
        self._comd_list = [0.0, 0.0, 0.0]
        self._w_right = 0.5
        self._zmp = None

    # ------------------------------------------------------------------ wrenches
    def _foot_wrench(self, i: int, ft) -> list:
        """[f, τ] (6 floats) of an ankle F/T reading moved to the sole-frame origin, in
        the sole frame: f_s = R f, τ_s = R τ + p × f_s."""
        (r0, r1, r2), (px, py, pz) = self._X_s_ft[i]
        fx, fy, fz, tx, ty, tz = ft
        f0 = r0[0] * fx + r0[1] * fy + r0[2] * fz
        f1 = r1[0] * fx + r1[1] * fy + r1[2] * fz
        f2 = r2[0] * fx + r2[1] * fy + r2[2] * fz
        t0 = r0[0] * tx + r0[1] * ty + r0[2] * tz + py * f2 - pz * f1
        t1 = r1[0] * tx + r1[1] * ty + r1[2] * tz + pz * f0 - px * f2
        t2 = r2[0] * tx + r2[1] * ty + r2[2] * tz + px * f1 - py * f0
        return [f0, f1, f2, t0, t1, t2]

    def _deflection(self, wrench: list, R: list, fz_min: float) -> list:
        """World-frame deflection R δ_p of a loaded sole frame (m); 0 without compliance or load."""
        C = self._compliance
        if C is None or wrench[2] < fz_min:
            return [0.0, 0.0, 0.0]
        w0, w1, w2, w3, w4, w5 = wrench
        c0, c1, c2 = C
        d0 = c0[0] * w0 + c0[1] * w1 + c0[2] * w2 + c0[3] * w3 + c0[4] * w4 + c0[5] * w5
        d1 = c1[0] * w0 + c1[1] * w1 + c1[2] * w2 + c1[3] * w3 + c1[4] * w4 + c1[5] * w5
        d2 = c2[0] * w0 + c2[1] * w1 + c2[2] * w2 + c2[3] * w3 + c2[4] * w4 + c2[5] * w5
        r0, r1, r2 = R
        return [r0[0] * d0 + r0[1] * d1 + r0[2] * d2, r1[0] * d0 + r1[1] * d1 + r1[2] * d2,
                r2[0] * d0 + r2[1] * d1 + r2[2] * d2]

    def foot_forces(self, ft_right, ft_left) -> tuple:
        """(F_z right, F_z left) (N): the normal forces of two ankle F/T readings in the
        sole frames (what decides contact)."""
        return (self._foot_wrench(0, np.asarray(ft_right, dtype=float).tolist())[2],
                self._foot_wrench(1, np.asarray(ft_left, dtype=float).tolist())[2])

    def _check(self, sensors: SensorReadings) -> tuple:
        """Fast path of ``SensorReadings.validate``: one finiteness test over all fields;
        on any problem the full validation runs and raises its detailed ``ValueError``."""
        try:
            q = np.asarray(sensors.q, dtype=float)
            R = np.asarray(sensors.imu_rotation, dtype=float)
            ftR = np.asarray(sensors.ft_right, dtype=float)
            ftL = np.asarray(sensors.ft_left, dtype=float)
            dq = np.asarray(sensors.dq, dtype=float)
            gyro = np.asarray(sensors.imu_gyro, dtype=float)
            ok = (q.shape == (self.nj,) and R.shape == (3, 3) and ftR.shape == (6,)
                  and ftL.shape == (6,) and dq.shape == (self.nj,) and gyro.shape == (3,)
                  and math.isfinite(sensors.t)
                  and np.isfinite(np.concatenate([q, R.ravel(), ftR, ftL, dq, gyro])).all())
        except (TypeError, ValueError):
            ok = False
        if not ok:
            sensors.validate(self.nj)  # raises with the field and index
            raise ValueError("malformed sensor readings")  # pragma: no cover
        return q, R, ftR, ftL, dq, gyro

    def update(self, sensors: SensorReadings, anchor_right, anchor_left, relocate: int | None = None,
               anchored=(True, True)) -> Observation:
        """Estimate the state at this tick.

        sensors: the tick's readings (validated here). anchor_right / anchor_left: (3,)
        world positions (m) of the sole frames of the feet as planned/last known.
        relocate: None, or 0 (right) / 1 (left): that foot's anchor is re-derived this tick
        through the other foot's anchor and the kinematics, ``a_i = a_j + (o_i − o_j)``
        (leg odometry at touchdown, ``walking_control.odometry``); the anchors used are
        returned in ``Observation.anchors``. anchored: (right, left) whether each foot's
        anchor holds (False for a swing foot not landed yet: it gets no weight, whatever
        its F_z).
        """
        pin = self._pin
        cfg = self.config
        qj, R_W_imu, ftR, ftL, dq_j, gyro = self._check(sensors)
        aR = np.asarray(anchor_right, dtype=float)
        aL = np.asarray(anchor_left, dtype=float)
        if aR.shape != (3,) or aL.shape != (3,):
            raise ValueError("observer anchors must be finite (3,) world positions in m")
        aR, aL = aR.tolist(), aL.tolist()
        if not all(map(math.isfinite, aR + aL)):
            raise ValueError("observer anchors must be finite (3,) world positions in m")
        t = float(sensors.t)
        model, data = self.model, self.data

        # --- forces first: they decide the anchor weight (scalar math: tiny vectors)
        fz_min = cfg.contact_fz_min
        wR = self._foot_wrench(0, ftR.tolist())
        wL = self._foot_wrench(1, ftL.tolist())
        fzR, fzL = wR[2], wL[2]
        gR = max(fzR, 0.0) if anchored[0] else 0.0
        gL = max(fzL, 0.0) if anchored[1] else 0.0
        total = gR + gL
        if total >= 2.0 * fz_min:
            self._w_right = gR / total
        elif anchored[0] != anchored[1]:
            self._w_right = 1.0 if anchored[0] else 0.0
        w = self._w_right

        # --- kinematics with the base at the origin, IMU orientation
        R_W_base = R_W_imu if self._imu_is_base else R_W_imu @ self._R_imu_base
        q = np.empty(self._nq)
        q[0:3] = 0.0
        q[3:7] = pin.Quaternion(R_W_base).coeffs()
        q[7:] = qj
        kinematic = self._kinematic_velocity
        if kinematic:
            pin.computeJointJacobians(model, data, q)
            Jc = pin.jacobianCenterOfMass(model, data, False)
        else:
            pin.centerOfMass(model, data, q, False)
        pin.updateFramePlacements(model, data)
        MR, ML = data.oMf[self._fs[0]], data.oMf[self._fs[1]]
        oR, oL = MR.translation.tolist(), ML.translation.tolist()
        RR, RL = MR.rotation.tolist(), ML.rotation.tolist()
        dR, dL = self._deflection(wR, RR, fz_min), self._deflection(wL, RL, fz_min)
        # where each loaded sole frame is now: its (unloaded) anchor moved by the foam's deflection
        sR = [aR[k] + dR[k] for k in range(3)]
        sL = [aL[k] + dL[k] for k in range(3)]
        if relocate == 0:
            sR = [sL[k] + oR[k] - oL[k] for k in range(3)]
            aR = [sR[k] - dR[k] for k in range(3)]
        elif relocate == 1:
            sL = [sR[k] + oL[k] - oR[k] for k in range(3)]
            aL = [sL[k] - dL[k] for k in range(3)]
        w1 = 1.0 - w
        base = [w * (sR[k] - oR[k]) + w1 * (sL[k] - oL[k]) for k in range(3)]
        q[0:3] = base
        c0 = data.com[0].tolist()
        com = [c0[k] + base[k] for k in range(3)]
        pR = [oR[k] + base[k] for k in range(3)]
        pL = [oL[k] + base[k] for k in range(3)]

        # --- COM velocity (raw), then the first-order low-pass
        if kinematic:
            LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            Ja = w * pin.getFrameJacobian(model, data, self._fs[0], LWA)[:3, 6:]
            if w1 != 0.0:
                Ja += w1 * pin.getFrameJacobian(model, data, self._fs[1], LWA)[:3, 6:]
            vj = ((Jc[:, 6:] - Ja) @ dq_j).tolist()
            om = (R_W_imu @ gyro).tolist()
            r = [com[k] - w * pR[k] - w1 * pL[k] for k in range(3)]
            raw = [om[1] * r[2] - om[2] * r[1] + vj[0],
                   om[2] * r[0] - om[0] * r[2] + vj[1],
                   om[0] * r[1] - om[1] * r[0] + vj[2]]
        elif self._com_prev is None:
            raw = None
        else:
            dt = t - self._t_prev
            if not dt > 0:
                dt = cfg.dt
            cp = self._com_prev
            raw = [(com[k] - cp[k]) / dt for k in range(3)]
        if raw is None:
            comd = [0.0, 0.0, 0.0]
        elif self._com_prev is None:
            comd = raw
        else:
            a_, v = self._alpha, self._comd_list
            comd = [v[k] + a_ * (raw[k] - v[k]) for k in range(3)]
        self._comd_raw = raw if raw is not None else [0.0, 0.0, 0.0]
        self._comd_list = comd
        self._comd = np.array(comd)
        self._com_prev = com
        self._t_prev = t

        # --- per-foot μ (sole frame, top face), ground CoP and world force
        h = cfg.sole_thickness
        mus, grounds, fws, contact = [], [], [], []
        for wr, p, R in ((wR, pR, RR), (wL, pL, RL)):
            fx, fy, fz, tx, ty, tz = wr
            on = fz >= fz_min
            contact.append(on)
            if on:
                x, y = -ty / fz, tx / fz
                mus.append([fx, fy, fz, x, y, tz - (x * fy - y * fx)])
                # moment at the point h below the sole origin: τ_g = τ + (0, 0, h) × f
                lx, ly = -(ty + h * fx) / fz, (tx - h * fy) / fz
            else:
                mus.append([0.0] * 6)
                lx = ly = 0.0
            grounds.append([p[k] + R[k][0] * lx + R[k][1] * ly - R[k][2] * h for k in range(3)])
            fws.append([R[k][0] * fx + R[k][1] * fy + R[k][2] * fz for k in range(3)])

        # --- ZMP of the feet in contact on the horizontal plane at their weighted height
        on = [i for i in (0, 1) if contact[i]]
        Fz = 0  # plain loops: the same sums, in the same order, as sum() over generators
        for i in on:
            Fz += fws[i][2]
        if on and Fz > 0:
            O0 = O1 = O2 = 0
            for i in on:
                f2, g = fws[i][2], grounds[i]
                O0 += f2 * g[0]
                O1 += f2 * g[1]
                O2 += f2 * g[2]
            O0, O1, O2 = O0 / Fz, O1 / Fz, O2 / Fz
            tx = ty = 0.0
            for i in on:
                g = grounds[i]
                d0, d1, d2 = g[0] - O0, g[1] - O1, g[2] - O2
                f0, f1, f2 = fws[i]
                tx += d1 * f2 - d2 * f1
                ty += d2 * f0 - d0 * f2
            zmp = np.array([O0 - ty / Fz, O1 + tx / Fz])
            zmp_valid = True
        else:
            zmp_valid = False
            zmp = np.array(com[:2]) if self._zmp is None else self._zmp.copy()
        self._zmp = zmp

        return Observation(
            t=t, q=q, com=np.array(com), comd=self._comd, comd_raw=np.array(self._comd_raw),
            zmp=zmp, zmp_valid=zmp_valid,
            fz=np.array([fzR, fzL]), contact=np.array(contact), mu=np.array(mus),
            cop_world=np.array([grounds[0][:2], grounds[1][:2]]),
            wrench_sole=np.array([wR, wL]),
            p_sole=np.array([pR, pL]), R_sole=np.array([RR, RL]), weight_right=w,
            anchors=np.array([aR, aL]),
        )
