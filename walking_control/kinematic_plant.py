"""A kinematic test/bench plant with linear-spring soles: *not* a simulation of the robot.

It stands in for the robot when the controller has to be exercised without the Exudyn
co-simulation (``softsole bench``, ``tests/test_controller.py``). Model:

- the robot is an ideal position-controlled robot: its joints are at the commanded
  angles, and the whole body is the commanded configuration (the controller's own
  integrated configuration, ``Controller.q_command``) moved by one small rigid
  displacement ε = (ρ, φ) (translation of the point O, rotation vector) that the soles'
  compliance allows;
- the net ground reaction is the static linear-inverted-pendulum wrench of the commanded
  motion: force ``F = M (ω² (c_x − z_x), ω² (c_y − z_y), g)`` through the ZMP
  ``z = c − c̈ / ω²`` (c̈ by a backward second difference of the commanded COM, passed
  through a first-order low-pass of ``accel_cutoff_hz`` = 20 Hz so that micrometre
  tick-to-tick jitter of the command, amplified by 1/dt², does not reach the forces;
  ω² = g / (c_z − h_g), h_g the ground height) with no horizontal moment there;
- each foot in contact stands on a linear sole, ``w_i = −K6 δ_i`` (the wrench the sole
  exerts on the foot at its top-face centre, ``SoleModel.K6``), where δ_i is the foot's
  sole-frame pose relative to its resting pose (the footprint where it touched down, at
  the rest height z = 0 of the sole frame, level);
- the static displacement ε* solves the 6 linear equations Σ_i w_i(ε*) = F at O (first
  order in ε), feet pulling (F_z,i ≤ 0) are released and the system re-solved. So the
  split between the feet depends on how each foot is pushed into its sole, which is
  what the admittance acts on. The body does not jump to ε*: it follows with a
  first-order lag of ``settle_time`` (default 50 ms), a crude stand-in for its inertia
  (without it, an instantaneous body tilt closes a tick-rate loop through the IMU, the
  COM-velocity estimate and the admittance that no real robot has); the wrenches are
  those of the lagged ε, so during a transient they do not sum exactly to F;
  A foot is a contact candidate while its commanded sole frame is below
  ``contact_height`` above the rest height;
- the sensors report exactly that: encoders = commanded joints, IMU = pelvis orientation
  (rotated by φ) and angular velocity (backward difference), ankle F/T = each foot's
  wrench moved to the sensor frame.

Two test hooks, each a known disturbance for a stabilizer test:

- ``landing_offsets = {("r" | "l", n): (dx, dy)}``: the n-th touchdown (1-based) of that
  foot lands (dx, dy) (m, world) away from where it was commanded — the offset grows while
  the foot comes down from 3 ``contact_height`` to the contact height — and stays there
  while it is on the ground: the leg's joints are deflected (a leg IK puts the sole frame at the
  commanded pose moved by (dx, dy)) and the encoders read the deflected angles — a foot
  pushed aside by a stone while the body stays where it was commanded (the initial stance
  is each foot's first touchdown). ``landings`` lists every touchdown (foot, time, x, y
  of its sole frame, m).
- ``zmp_lag = T`` (s): the net ground reaction passes through a ZMP that follows the
  ZMP *command* given in ``sensors(..., zmp_command=u)`` as a first-order lag of time
  constant T, ``z_{k+1} = a z_k + (1 − a) u_k``, a = exp(−dt/T), instead of the ZMP of
  the commanded motion (z on the ground plane) — a plant whose ZMP lag is known (the T_p
  estimate's test; with ``settle_time = 0`` the feet's wrenches pass exactly through z).

Simplifications, on purpose: the soles are linear (no lift-off of part of a sole, CoP
not confined to the footprint), the dynamics are the LIPM's (no angular momentum), and
the displacement is first order. This plant checks the wiring, signs and convergence of
the controller and gives a realistic tick sequence for timing, not stabilization on
gravel — that is the co-simulation's job.
"""

from __future__ import annotations

import math

import numpy as np

from sole_fem.geometry import rot_z, skew
from walking_control.sensors import SensorReadings

__all__ = ["KinematicPlant"]


class KinematicPlant:
    """Sensors of the commanded robot standing on linear soles (see module docstring).

    model: the Pinocchio model; sole: ``sole_fem.model.SoleModel`` (its ``K6``; default
    ``SoleModel.default()``); mass: robot mass M (kg, default: the model's);
    ground_z: height of the ground (foam bottom) in W (m); contact_height (m); dt (s).
    """

    def __init__(
        self,
        model,
        sole=None,
        mass: float | None = None,
        ground_z: float = -0.02,
        contact_height: float = 0.005,
        dt: float = 0.005,
        gravity: float = 9.81,
        accel_cutoff_hz: float = 20.0,
        settle_time: float = 0.05,
        landing_offsets=None,
        zmp_lag: float | None = None,
    ):
        import pinocchio as pin

        if sole is None:
            from sole_fem.model import SoleModel

            sole = SoleModel.default()
        self._pin = pin
        self.model = model
        self.data = model.createData()
        self.K6 = np.asarray(sole.K6, dtype=float)
        self.mass = float(pin.computeTotalMass(model) if mass is None else mass)
        self.ground_z = float(ground_z)
        self.rest_z = self.ground_z + float(sole.thickness)
        self.contact_height = float(contact_height)
        self.dt = float(dt)
        self.g = float(gravity)
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * accel_cutoff_hz * self.dt)
        self._beta = 1.0 if settle_time <= 0 else 1.0 - math.exp(-self.dt / settle_time)
        f = {n: model.getFrameId(n) for n in ("r_sole", "l_sole", "r_ankle_ft", "l_ankle_ft", "pelvis_imu")}
        self._f = f
        self.landing_offsets = dict(landing_offsets or {})
        for (key, n), off in self.landing_offsets.items():
            if key not in ("r", "l") or not (isinstance(n, int) and n >= 1) or len(off) != 2:
                raise ValueError("landing_offsets maps ('r' | 'l', n >= 1) to (dx, dy) in m")
        if zmp_lag is not None and not (math.isfinite(zmp_lag) and zmp_lag > 0):
            raise ValueError(f"zmp_lag must be a positive time constant in s, got {zmp_lag!r}")
        self._lag_a = None if zmp_lag is None else math.exp(-self.dt / zmp_lag)
        self._push_height = 3.0 * self.contact_height  # a landing offset grows below this
        from walking_control.robot_table import JOINT_NAMES

        legs = {"r": "R_", "l": "L_"}
        self._leg_v = {
            k: np.array(
                [
                    6 + i
                    for i, n in enumerate(JOINT_NAMES)
                    if n.startswith(p) and ("HIP" in n or "KNEE" in n or "ANKLE" in n)
                ]
            )
            for k, p in legs.items()
        }
        self._X_s_ft = {}
        for key in ("r", "l"):
            Fs, Ff = model.frames[f[f"{key}_sole"]], model.frames[f[f"{key}_ankle_ft"]]
            X = Fs.placement.actInv(Ff.placement)
            self._X_s_ft[key] = (X.rotation.copy(), X.translation.copy())
        self.reset()

    def reset(self) -> None:
        self._coms: list[np.ndarray] = []
        self._cdd = np.zeros(3)
        self._R_imu_prev = None
        self._q_prev = None
        self._rest: dict[str, tuple] = {}
        self.zmp = None
        self.eps = np.zeros(6)
        self.contact = {"r": False, "l": False}
        self.wrench = {"r": np.zeros(6), "l": np.zeros(6)}
        self._n_landings = {"r": 0, "l": 0}
        self._airborne = {"r": True, "l": True}
        self._full_offset = {"r": (0.0, 0.0), "l": (0.0, 0.0)}
        self._logged = {"r": False, "l": False}
        self._offset: dict[str, tuple[float, float]] = {}  # foot -> (dx, dy) while it is deflected
        self.landings: list = []  # (foot, t, x, y) of every footprint
        self._zmp_lagged = None

    # ------------------------------------------------------------------ statics
    def _solve(self, feet: dict, O: np.ndarray, W_net: np.ndarray):
        """Static ε* and, per foot, (δ⁰, T) with δ = δ⁰ + T ε for the feet in ``feet``
        (key -> (p, R, p_G, R_G)). T maps ε (at O, world) to the sole-frame pose change;
        the map of the sole-frame wrench to the net wrench at O is its transpose A = Tᵀ."""
        Msum = np.zeros((6, 6))
        rhs = W_net.copy()
        parts = {}
        K = self.K6
        for key, (p, R, pG, RG) in feet.items():
            d0 = np.concatenate([RG.T @ (p - pG), np.asarray(self._pin.log3(RG.T @ R))])
            A = np.zeros((6, 6))
            A[:3, :3] = RG
            A[3:, :3] = skew(p - O) @ RG
            A[3:, 3:] = RG
            AK = A @ K
            Msum += AK @ A.T
            rhs += AK @ d0
            parts[key] = (d0, A.T)
        eps = -np.linalg.solve(Msum, rhs)
        return eps, parts

    def _wrenches(self, parts: dict, eps: np.ndarray) -> dict:
        return {key: -self.K6 @ (d0 + T @ eps) for key, (d0, T) in parts.items()}

    def _deflect(self, q: np.ndarray) -> np.ndarray:
        """The commanded configuration with each deflected leg's joints moved so that its
        sole frame sits at the commanded pose shifted by the foot's landing offset."""
        pin = self._pin
        model, data = self.model, self.data
        if not self._offset:
            return q
        pin.framesForwardKinematics(model, data, q)
        targets = {}
        for key, (dx, dy) in self._offset.items():
            M = data.oMf[self._f[f"{key}_sole"]]
            targets[key] = pin.SE3(M.rotation, M.translation + np.array([dx, dy, 0.0]))
        qa = q.copy()
        for _ in range(6):
            pin.computeJointJacobians(model, data, qa)
            pin.updateFramePlacements(model, data)
            for key, target in targets.items():
                fid = self._f[f"{key}_sole"]
                err = pin.log6(data.oMf[fid].actInv(target)).vector
                J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)[:, self._leg_v[key]]
                qa[self._leg_v[key] + 1] += np.linalg.solve(J, err)
        return qa

    def sensors(self, q, t: float, zmp_command=None) -> SensorReadings:
        """Readings of the plant at commanded configuration ``q`` (nq,), time ``t`` (s);
        ``zmp_command`` (2,) (m): the controller's ZMP command, used with ``zmp_lag``."""
        pin = self._pin
        model, data = self.model, self.data
        q = np.asarray(q, dtype=float)
        # touchdowns on the command, then the deflection of the legs that landed off
        pin.framesForwardKinematics(model, data, q)
        h0 = self._push_height
        for key in ("r", "l"):
            p = data.oMf[self._f[f"{key}_sole"]].translation
            h = p[2] - self.rest_z
            if h >= h0:
                self._offset.pop(key, None)
                self._airborne[key] = True
                continue
            if self._airborne[key]:  # coming down after a swing (or the first reading)
                self._airborne[key] = False
                self._n_landings[key] += 1
                off = self.landing_offsets.get((key, self._n_landings[key]))
                self._full_offset[key] = (0.0, 0.0) if off is None else (float(off[0]), float(off[1]))
                self._logged[key] = False
            # the push grows from h0 down to the contact height, then holds
            frac = min(max((h0 - h) / (h0 - self.contact_height), 0.0), 1.0)
            dx, dy = self._full_offset[key]
            if dx or dy:
                self._offset[key] = (frac * dx, frac * dy)
            if h < self.contact_height and not self._logged[key]:
                self._logged[key] = True
                self.landings.append((key, float(t), float(p[0] + dx), float(p[1] + dy)))
        q = self._deflect(q)
        com = np.array(pin.centerOfMass(model, data, q))
        pin.updateFramePlacements(model, data)
        self._coms = (self._coms + [com])[-3:]
        if len(self._coms) == 3:
            raw = (self._coms[2] - 2 * self._coms[1] + self._coms[0]) / self.dt**2
            self._cdd = self._cdd + self._alpha * (raw - self._cdd)
        cdd = self._cdd
        w2 = self.g / max(com[2] - self.ground_z, 1e-3)
        zmp = com[:2] - cdd[:2] / w2
        if self._lag_a is not None:
            if self._zmp_lagged is None:
                self._zmp_lagged = zmp.copy()
            elif zmp_command is not None:
                u = np.asarray(zmp_command, dtype=float)[:2]
                self._zmp_lagged = self._lag_a * self._zmp_lagged + (1.0 - self._lag_a) * u
            zmp = self._zmp_lagged.copy()
        self.zmp = zmp
        F = self.mass * np.array([w2 * (com[0] - zmp[0]), w2 * (com[1] - zmp[1]), self.g])
        # the lagged ZMP is a point of the ground (where the observer measures the ZMP)
        O = np.array([zmp[0], zmp[1], self.rest_z if self._lag_a is None else self.ground_z])
        W_net = np.concatenate([F, np.zeros(3)])

        cand = {}
        for key in ("r", "l"):
            M = data.oMf[self._f[f"{key}_sole"]]
            p, R = M.translation.copy(), M.rotation.copy()
            if p[2] - self.rest_z < self.contact_height:
                if key not in self._rest:  # touch-down: the footprint is where it lands
                    yaw = math.atan2(R[1, 0], R[0, 0])
                    self._rest[key] = (np.array([p[0], p[1], self.rest_z]), rot_z(yaw))
                cand[key] = (p, R) + self._rest[key]
            else:
                self._rest.pop(key, None)
        eps = self.eps
        wr = {}
        for _ in range(3):
            if not cand:
                break
            eps_static, parts = self._solve(cand, O, W_net)
            beta = 1.0 if self._q_prev is None else self._beta  # start settled
            eps = self.eps + beta * (eps_static - self.eps)
            wr = self._wrenches(parts, eps)
            pulling = [k for k, w in wr.items() if w[2] <= 0.0]
            if not pulling:
                break
            for k in pulling:
                cand.pop(k)
                self._rest.pop(k, None)
            wr = {}
        self.eps = eps
        self.contact = {k: k in wr for k in ("r", "l")}
        self.wrench = {k: wr.get(k, np.zeros(6)) for k in ("r", "l")}

        R_phi = np.asarray(pin.exp3(eps[3:]))
        ft = {}
        for key in ("r", "l"):
            w = self.wrench[key]
            if key in wr:  # the sole's wrench is in the footprint's axes: turn it into the foot's
                Rw = (R_phi @ cand[key][1]).T @ cand[key][3]
                w = np.concatenate([Rw @ w[:3], Rw @ w[3:]])
            R_s_ft, p_s_ft = self._X_s_ft[key]
            f, tau = w[:3], w[3:]
            ft[key] = np.concatenate([R_s_ft.T @ f, R_s_ft.T @ (tau - np.cross(p_s_ft, f))])

        R_imu = R_phi @ data.oMf[self._f["pelvis_imu"]].rotation
        if self._q_prev is None:
            dq = np.zeros(model.nv - 6)
            gyro = np.zeros(3)
        else:
            dq = (q[7:] - self._q_prev[7:]) / self.dt
            gyro = np.asarray(pin.log3(self._R_imu_prev.T @ R_imu)) / self.dt
        self._q_prev = q.copy()
        self._R_imu_prev = R_imu
        self.com = com + eps[:3] + np.cross(eps[3:], com - O)
        return SensorReadings(
            t=float(t), q=q[7:].copy(), dq=dq, imu_rotation=R_imu, imu_gyro=gyro, ft_right=ft["r"], ft_left=ft["l"]
        )
