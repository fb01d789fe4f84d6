"""The HRP-4-class robot as an Exudyn ``ObjectKinematicTree`` with a floating base.

Built from the same parameter table as the controller's Pinocchio model
(``walking_control.robot_table.load_robot_table``), so both see one robot.

Coordinates (``n = 40``, all minimal):

- ``q_e[0:3]``  base position ``p_W_pelvis`` (three virtual prismatic joints along
  world x, y, z) [m];
- ``q_e[3:6]``  base orientation as Z-Y-X angles ``(yaw, pitch, roll)``, i.e.
  ``R_W_pelvis = Rz(yaw) Ry(pitch) Rx(roll)`` (three virtual revolute joints) [rad];
- ``q_e[6:40]`` the 34 actuated joints in ``JOINT_NAMES`` (Pinocchio) order [rad].

The five virtual base links are massless; the pelvis is the sixth link. All body
frames are aligned with their parent in the zero configuration (no constant joint
rotations), exactly as in the table.

Servos (HRP-4 is position controlled): each actuated joint is a stiff PD servo
computed in C++ by the kinematic tree; its gains and its targets interpolated over
each control period are in :mod:`cosim.servos` (:class:`~cosim.servos.ServoGains`,
:class:`~cosim.servos.ServoTargets`).

Torque limits (the table's ``effort``) are applied per joint and per integration
step by :meth:`ExudynRobot.servo_step`: at the start of every step the PD torque is
evaluated at the current state; for a joint whose PD torque exceeds its limit the
position reference of that step is moved so that the PD torque at the step start
equals ``sign(tau) * effort`` (reference-side anti-windup). The PD stays implicit
inside the step, so saturation cannot destabilize it; within one 1 ms step the
torque departs from the limit only by ``Kp dq + Kd d(dq/dt)`` of that step.
(Switching the gains off and applying the limit as an explicit torque was tried
first: with the stiff leg servos it chattered and the feet hammered the ground.)
"""

from __future__ import annotations

import math
import sys
from typing import Any

sys.exudynFast = True  # type: ignore[attr-defined]  # a flag exudyn reads from sys; the fast module (no range checks): 1.6-1.8x faster (measured, 2 cores)

import numpy as np  # noqa: E402

from cosim.servos import ServoGains, ServoTargets, joint_axis_inertias  # noqa: E402
from cosim.zyx_angles import angular_rate_map, quaternion_zyx, rotation_zyx, zyx_from_rotation  # noqa: E402
from walking_control.robot_model import build_pinocchio_model, half_sitting_joints  # noqa: E402
from walking_control.robot_table import JOINT_NAMES, RobotTable, load_robot_table  # noqa: E402

__all__ = [
    "ExudynRobot",
    "N_BASE",
    "N_JOINTS",
    "N_COORDS",
    "GRAVITY",
    "ServoGains",
    "ServoTargets",
    "rotation_zyx",
    "zyx_from_rotation",
    "quaternion_zyx",
    "angular_rate_map",
]

N_BASE = 6
N_JOINTS = len(JOINT_NAMES)
N_COORDS = N_BASE + N_JOINTS
GRAVITY = 9.81


class ExudynRobot:
    """The robot's kinematic tree, its servos and the Exudyn <-> Pinocchio maps.

    Create, then :meth:`add_to` an Exudyn ``MainSystem`` (before ``Assemble``).
    Attributes: ``table``, ``model`` / ``data`` (Pinocchio, for kinematics),
    ``n`` (= 40 coordinates), ``joint_names``, ``mass`` [kg], ``kp`` / ``kd`` (34,),
    ``effort`` (34,) [N·m], ``link_of_body`` (body name -> Exudyn link index).

    ``payload`` [kg]: a point mass at the centre of mass of ``payload_body`` (default
    the torso), carried by the simulated robot (its Exudyn tree and the Pinocchio
    ``model`` of its ground truth; ``mass`` includes it). The servo gains stay those
    of the ``table`` without it; the controller's own model never sees it.
    """

    def __init__(
        self,
        table: RobotTable | None = None,
        gains: ServoGains | None = None,
        payload: float = 0.0,
        payload_body: str = "torso",
    ):

        self.table = table or load_robot_table()
        self.gains = gains or ServoGains()
        if not (math.isfinite(payload) and payload >= 0):
            raise ValueError(f"payload must be a mass >= 0 kg, got {payload!r}")
        if payload_body not in {b.name for b in self.table.bodies}:
            raise ValueError(f"payload_body {payload_body!r} is not a body of the robot table")
        self.payload = float(payload)
        self.payload_body = payload_body
        self.loaded_table = self.table
        if self.payload:
            from dataclasses import replace

            self.loaded_table = replace(
                self.table,
                bodies=[
                    replace(b, mass=b.mass + self.payload) if b.name == payload_body else b for b in self.table.bodies
                ],
            )
        self.model = build_pinocchio_model(self.loaded_table)
        self.data = self.model.createData()
        self.n = N_COORDS
        self.joint_names = list(JOINT_NAMES)
        self.mass = self.loaded_table.total_mass
        self.link_of_body: dict[str, int] = {}
        bodies = self.table.bodies
        if bodies[0].parent is not None:
            raise ValueError("the robot table's first body must be the root (pelvis)")
        for k, b in enumerate(bodies):
            self.link_of_body[b.name] = N_BASE - 1 + k
        efforts = []
        for b in bodies[1:]:
            assert b.limits is not None  # the robot table gives every non-root body a joint, an axis and limits
            efforts.append(b.limits.effort)
        self.effort = np.array(efforts)
        # gains: Kp from the torque limits, Kd critically damped on the inertia the
        # joint moves (leg joints: the larger of the foot side and the body side)
        self.kp = self.effort / self.gains.full_torque_error
        self.joint_inertia = joint_axis_inertias(self.model, self.data, self.table, half_sitting_joints(self.table))
        self.kd = 2.0 * self.gains.damping_ratio * np.sqrt(self.kp * self.joint_inertia)
        self._frame_ids = {f.name: self.model.getFrameId(f.name) for f in self.model.frames}
        self.mbs: Any = None  # the exudyn MainSystem, once added
        self.node = None
        self.object = None
        self._saturated = np.zeros(N_JOINTS, dtype=bool)
        self._any_saturated = False
        self.last_servo_torque = np.zeros(N_JOINTS)
        self._pos = np.zeros(self.n)
        self._vel = np.zeros(self.n)
        self._zeros_j = np.zeros(N_JOINTS)

    # ------------------------------------------------------------------ Exudyn model
    def add_to(self, mbs, q0: np.ndarray, v0: np.ndarray | None = None):
        """Add the node and the kinematic tree to ``mbs`` with initial Exudyn
        coordinates ``q0`` (40,) and velocities ``v0``. Returns the object index."""
        import exudyn as exu
        import exudyn.itemInterface as eii

        q0 = np.asarray(q0, dtype=float)
        v0 = np.zeros(self.n) if v0 is None else np.asarray(v0, dtype=float)
        if q0.shape != (self.n,) or v0.shape != (self.n,):
            raise ValueError(f"initial coordinates must have shape ({self.n},)")
        JT = exu.JointType
        revolute = {"x": JT.RevoluteX, "y": JT.RevoluteY, "z": JT.RevoluteZ}
        jtypes = [JT.PrismaticX, JT.PrismaticY, JT.PrismaticZ, JT.RevoluteZ, JT.RevoluteY, JT.RevoluteX]
        parents = [-1, 0, 1, 2, 3, 4]
        offsets = [[0.0, 0.0, 0.0]] * N_BASE
        masses = [0.0] * (N_BASE - 1)
        coms = [[0.0, 0.0, 0.0]] * (N_BASE - 1)
        inertias = [np.zeros((3, 3))] * (N_BASE - 1)
        for b in self.loaded_table.bodies:
            if b.parent is not None:
                assert b.axis is not None  # the robot table gives every non-root body a joint, an axis and limits
                jtypes.append(revolute[b.axis])
                parents.append(self.link_of_body[b.parent])
                offsets.append([float(v) for v in b.origin])
            masses.append(float(b.mass))
            coms.append([float(v) for v in b.com])
            inertias.append(np.asarray(b.inertia, dtype=float))
        self.node = mbs.AddNode(
            eii.NodeGenericODE2(
                referenceCoordinates=[0.0] * self.n,
                initialCoordinates=q0.tolist(),
                initialCoordinates_t=v0.tolist(),
                numberOfODE2Coordinates=self.n,
            )
        )
        kp = np.r_[np.zeros(N_BASE), self.kp]
        kd = np.r_[np.zeros(N_BASE), self.kd]
        self.object = mbs.AddObject(
            eii.ObjectKinematicTree(
                nodeNumber=self.node,
                jointTypes=jtypes,
                linkParents=parents,
                jointTransformations=exu.Matrix3DList([np.eye(3)] * self.n),
                jointOffsets=exu.Vector3DList(offsets),
                linkInertiasCOM=exu.Matrix3DList(inertias),
                linkCOMs=exu.Vector3DList(coms),
                linkMasses=masses,
                gravity=[0.0, 0.0, -GRAVITY],
                jointForceVector=[0.0] * self.n,
                jointPControlVector=kp.tolist(),
                jointDControlVector=kd.tolist(),
                jointPositionOffsetVector=q0.tolist(),
                jointVelocityOffsetVector=[0.0] * self.n,
                visualization=eii.VObjectKinematicTree(show=False),
            )
        )
        self.mbs = mbs
        self._saturated[:] = False
        self._any_saturated = False
        return self.object

    def servo_step(self, q_e: np.ndarray, v_e: np.ndarray, q_ref: np.ndarray, dq_ref: np.ndarray) -> None:
        """Set the servo targets for the coming step and apply the torque limits
        (see module docstring). ``q_e``, ``v_e``: current Exudyn state (40,);
        ``q_ref``, ``dq_ref``: joint references (34,)."""
        mbs, obj = self.mbs, self.object
        if not self.gains.velocity_feedforward:
            dq_ref = self._zeros_j
        tau = self.kp * (q_ref - q_e[N_BASE:]) + self.kd * (dq_ref - v_e[N_BASE:])
        self._pos[N_BASE:] = q_ref
        self._vel[N_BASE:] = dq_ref
        if not self.gains.torque_limits:
            mbs.SetObjectParameter(obj, "jointPositionOffsetVector", self._pos.tolist())
            mbs.SetObjectParameter(obj, "jointVelocityOffsetVector", self._vel.tolist())
            self.last_servo_torque = tau
            return
        sat = np.abs(tau) > self.effort
        any_sat = bool(sat.any())
        if any_sat:
            # keep the (implicit, stable) C++ PD but move the saturated joints'
            # position references so that the PD torque at the step start equals
            # the limit: q_ref' = q + (tau_lim - Kd (dq_ref - dq)) / Kp
            tau_lim = np.clip(tau, -self.effort, self.effort)
            qj = q_e[N_BASE:]
            q_mod = qj + (tau_lim - self.kd * (dq_ref - v_e[N_BASE:])) / self.kp
            self._pos[N_BASE:][sat] = q_mod[sat]
            tau = tau_lim
        mbs.SetObjectParameter(obj, "jointPositionOffsetVector", self._pos.tolist())
        mbs.SetObjectParameter(obj, "jointVelocityOffsetVector", self._vel.tolist())
        self._saturated = sat
        self._any_saturated = any_sat
        self.last_servo_torque = tau

    @property
    def saturated(self) -> np.ndarray:
        """(34,) bool: joints whose torque was clamped in the last step."""
        return self._saturated.copy()

    # ------------------------------------------------------- coordinate conversions
    def to_pinocchio(self, q_e: np.ndarray, v_e: np.ndarray | None = None):
        """Exudyn coordinates (40,) [and velocities] -> Pinocchio ``q`` (41,)
        [and ``v`` (40,), base twist in the pelvis frame]."""
        import pinocchio as pin

        q_e = np.asarray(q_e, dtype=float)
        R = rotation_zyx(q_e[3], q_e[4], q_e[5])
        q = np.empty(self.model.nq)
        q[0:3] = q_e[0:3]
        q[3:7] = pin.Quaternion(R).coeffs()
        q[7:] = q_e[N_BASE:]
        if v_e is None:
            return q
        v_e = np.asarray(v_e, dtype=float)
        E = angular_rate_map(q_e[3], q_e[4])
        v = np.empty(self.model.nv)
        v[0:3] = R.T @ v_e[0:3]
        v[3:6] = R.T @ (E @ v_e[3:6])
        v[6:] = v_e[N_BASE:]
        return q, v

    def from_pinocchio(self, q: np.ndarray, v: np.ndarray | None = None):
        """Pinocchio ``q`` (41,) [and ``v`` (40,)] -> Exudyn coordinates (40,)
        [and velocities]."""
        import pinocchio as pin

        q = np.asarray(q, dtype=float)
        R = pin.Quaternion(q[3:7]).normalized().toRotationMatrix()
        q_e = np.empty(self.n)
        q_e[0:3] = q[0:3]
        q_e[3:6] = zyx_from_rotation(R)
        q_e[N_BASE:] = q[7:]
        if v is None:
            return q_e
        v = np.asarray(v, dtype=float)
        E = angular_rate_map(q_e[3], q_e[4])
        v_e = np.empty(self.n)
        v_e[0:3] = R @ v[0:3]
        v_e[3:6] = np.linalg.solve(E, R @ v[3:6])
        v_e[N_BASE:] = v[6:]
        return q_e, v_e

    def velocity_map_blocks(self, q_e: np.ndarray):
        """(R^T, R^T E): the base blocks of ``v_pin = T(q_e) @ v_e``."""
        R = rotation_zyx(q_e[3], q_e[4], q_e[5])
        E = angular_rate_map(q_e[3], q_e[4])
        return R.T, R.T @ E

    def frame_id(self, name: str) -> int:
        try:
            return self._frame_ids[name]
        except KeyError:
            raise ValueError(f"no frame named {name!r} in the robot model") from None

    def frame_jacobian_exudyn(self, q_pin: np.ndarray, fid: int, RT: np.ndarray, RTE: np.ndarray) -> np.ndarray:
        """Jacobian (6, 40) of frame ``fid``'s world twist ``[v_origin; omega]``
        (both in world axes) with respect to the Exudyn velocities. Needs a prior
        ``pinocchio.forwardKinematics`` / ``computeJointJacobians`` at ``q_pin``."""
        import pinocchio as pin

        J = pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)
        Je = np.empty((6, self.n))
        Je[:, 0:3] = J[:, 0:3] @ RT
        Je[:, 3:6] = J[:, 3:6] @ RTE
        Je[:, 6:] = J[:, 6:]
        return Je

    def kinematics(self, q_e: np.ndarray, v_e: np.ndarray | None = None) -> None:
        """Run Pinocchio forward kinematics (frames, and joint Jacobians) for the
        Exudyn state; read results from ``self.data``."""
        import pinocchio as pin

        if v_e is None:
            q = self.to_pinocchio(q_e)
            pin.framesForwardKinematics(self.model, self.data, q)
        else:
            q, v = self.to_pinocchio(q_e, v_e)
            pin.forwardKinematics(self.model, self.data, q, v)
            pin.updateFramePlacements(self.model, self.data)
        return q

    def com(self, q_e: np.ndarray) -> np.ndarray:
        """Centre of mass in the world [m] (Pinocchio, same table)."""
        import pinocchio as pin

        return np.array(pin.centerOfMass(self.model, self.data, self.to_pinocchio(q_e)))

    def exudyn_q_for(self, q_joints: np.ndarray, base_xyz, base_yaw_pitch_roll=(0, 0, 0)):
        """Exudyn coordinates for given joints (34,), base position [m] and Z-Y-X angles."""
        q_joints = np.asarray(q_joints, dtype=float)
        if q_joints.shape != (N_JOINTS,) or not np.all(np.isfinite(q_joints)):
            raise ValueError(
                f"q_joints must be {N_JOINTS} finite joint angles in rad "
                f"(JOINT_NAMES order), got shape {q_joints.shape}"
            )
        return np.r_[np.asarray(base_xyz, dtype=float), np.asarray(base_yaw_pitch_roll, float), q_joints]
