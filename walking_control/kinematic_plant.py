"""A kinematic test/bench plant: *not* a simulation of the robot.

It stands in for the robot when the controller has to be exercised without the
Exudyn co-simulation (``softsole bench``, ``tests/test_controller.py``):

- the robot is an ideal position-controlled robot that *is* at the commanded
  configuration (joints and floating base: the controller's own integrated
  configuration, ``Controller.q_command``);
- the ground reaction is the linear-inverted-pendulum wrench of that motion,
  ``F = M (ω² (c_x − z_x), ω² (c_y − z_y), g)`` with the ZMP ``z = c − c̈ / ω²``
  (c̈ by a backward second difference of the configuration's COM, ω² = g / (c_z − h_g)
  with h_g the ground height);
- the wrench is split between the feet that touch the ground (sole frame less than
  ``contact_height`` above its resting height, ``ground_z + sole_thickness``): the
  vertical force by the lever rule along the feet line, the moment about that line
  half on each foot (the ankle-torque-minimizing split), tangential forces in the same
  ratio, each CoP clipped to its footprint; a single foot in contact takes it all with
  its CoP at the ZMP (clipped);
- the sensors report exactly that: encoders = commanded joints, IMU = pelvis
  orientation and angular velocity (backward difference), ankle F/T = the wrench on the
  foot moved to the sensor frame.

The forces do not depend on how hard a foot is pushed into the ground, so the
admittance loop cannot change them here: this plant checks wiring, signs of the
kinematic chain, absence of NaNs and timing, not stabilization.
"""
from __future__ import annotations

import math

import numpy as np

from walking_control.sensors import SensorReadings

__all__ = ["KinematicPlant"]


class KinematicPlant:
    """Sensors synthesized from a commanded configuration (see module docstring).

    model: the Pinocchio model; mass: robot mass M (kg, default: the model's);
    sole_thickness, ground_z, contact_height, foot_length, foot_width: m; dt: s.
    """

    def __init__(self, model, mass: float | None = None, sole_thickness: float = 0.02,
                 ground_z: float = -0.02, contact_height: float = 0.005,
                 foot_length: float = 0.224, foot_width: float = 0.13, dt: float = 0.005,
                 gravity: float = 9.81):
        import pinocchio as pin

        self._pin = pin
        self.model = model
        self.data = model.createData()
        self.mass = float(pin.computeTotalMass(model) if mass is None else mass)
        self.h = float(sole_thickness)
        self.ground_z = float(ground_z)
        self.contact_height = float(contact_height)
        self.half = (0.5 * foot_length, 0.5 * foot_width)
        self.dt = float(dt)
        self.g = float(gravity)
        self._f = {n: model.getFrameId(n) for n in
                   ("r_sole", "l_sole", "r_ankle_ft", "l_ankle_ft", "pelvis_imu")}
        self.reset()

    def reset(self) -> None:
        self._coms: list[np.ndarray] = []
        self._q_prev = None
        self._R_imu_prev = None
        self.zmp = None
        self.contact = (False, False)

    def _clip_to_foot(self, cop_w, M) -> np.ndarray:
        """Clip a world CoP (x, y) into the footprint of the sole frame M; returns the
        ground point (3,) in W on the plane ``sole_thickness`` below the sole frame."""
        local = M.rotation.T @ (np.array([cop_w[0], cop_w[1], M.translation[2]]) - M.translation)
        x = min(max(local[0], -self.half[0]), self.half[0])
        y = min(max(local[1], -self.half[1]), self.half[1])
        return M.translation + M.rotation @ np.array([x, y, -self.h])

    def sensors(self, q, t: float) -> SensorReadings:
        """Readings of the plant standing at configuration ``q`` (nq,) at time ``t`` (s)."""
        pin = self._pin
        model, data = self.model, self.data
        q = np.asarray(q, dtype=float)
        com = np.array(pin.centerOfMass(model, data, q))
        pin.updateFramePlacements(model, data)
        self._coms = (self._coms + [com])[-3:]
        if len(self._coms) == 3:
            cdd = (self._coms[2] - 2 * self._coms[1] + self._coms[0]) / self.dt**2
        else:
            cdd = np.zeros(3)
        w2 = self.g / max(com[2] - self.ground_z, 1e-3)
        zmp = com[:2] - cdd[:2] / w2
        self.zmp = zmp
        F = self.mass * np.array([w2 * (com[0] - zmp[0]), w2 * (com[1] - zmp[1]), self.g])

        MR, ML = data.oMf[self._f["r_sole"]], data.oMf[self._f["l_sole"]]
        rest = self.ground_z + self.h
        inR = MR.translation[2] - rest < self.contact_height
        inL = ML.translation[2] - rest < self.contact_height
        self.contact = (bool(inR), bool(inL))
        forces = {"r": np.zeros(3), "l": np.zeros(3)}
        points = {"r": MR.translation.copy(), "l": ML.translation.copy()}
        if inR and inL:
            pR, pL = MR.translation[:2], ML.translation[:2]
            d = pL - pR
            L = math.hypot(d[0], d[1])
            u = d / L
            n = np.array([-u[1], u[0]])
            s = float(np.clip((zmp - pR) @ u / L, 0.0, 1.0))
            hoff = float((zmp - pR) @ n)
            for key, share, p, M in (("r", 1.0 - s, pR, MR), ("l", s, pL, ML)):
                if share <= 1e-9:
                    continue
                off = 0.5 * hoff / share  # each foot carries half the moment F_z·h
                points[key] = self._clip_to_foot(p + off * n, M)
                forces[key] = share * F
        elif inR or inL:
            key, M = ("r", MR) if inR else ("l", ML)
            points[key] = self._clip_to_foot(zmp, M)
            forces[key] = F.copy()

        ft = {}
        for key in ("r", "l"):
            Mft = data.oMf[self._f[f"{key}_ankle_ft"]]
            fw = forces[key]
            tau_w = np.cross(points[key] - Mft.translation, fw)
            ft[key] = np.concatenate([Mft.rotation.T @ fw, Mft.rotation.T @ tau_w])

        R_imu = data.oMf[self._f["pelvis_imu"]].rotation.copy()
        if self._q_prev is None:
            dq = np.zeros(model.nv - 6)
            gyro = np.zeros(3)
        else:
            dq = (q[7:] - self._q_prev[7:]) / self.dt
            gyro = np.asarray(pin.log3(self._R_imu_prev.T @ R_imu)) / self.dt
        self._q_prev = q.copy()
        self._R_imu_prev = R_imu
        return SensorReadings(t=float(t), q=q[7:].copy(), dq=dq, imu_rotation=R_imu,
                              imu_gyro=gyro, ft_right=ft["r"], ft_left=ft["l"])
