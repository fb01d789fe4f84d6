"""The HRP-4-class robot, generated from one parameter table.

``data/robots/hrp4_class.toml`` is the single source of truth. From it

- ``walking_control.robot_table`` builds :class:`RobotTable` — the validated,
  mirrored, expanded table: bodies in tree order (:class:`Body`) and operational
  frames (:class:`Frame`), with its conventions (units, frames);
- this module builds :func:`build_pinocchio_model` — a Pinocchio model with a
  free-flyer root, used by the controller — and :func:`half_sitting_joints` /
  :func:`half_sitting_q`, the standard standing posture, and :func:`robot_summary`;
- ``walking_control.robot_urdf`` writes :func:`urdf_string` / :func:`write_urdf` — a
  URDF for other tools (the committed ``data/robots/hrp4_class.urdf`` is checked
  against it by the tests).

The Exudyn model of the co-simulation (``cosim``) is built from the same
:class:`RobotTable`. The table's and the URDF's names are re-exported here, so
``walking_control.robot_model`` stays the one place to import the robot from.
"""

from __future__ import annotations

import numpy as np

from walking_control.robot_table import (
    DATA_DIR,
    DEFAULT_TABLE,
    FOOT_BODIES,
    FT_FRAMES,
    IMU_FRAME,
    JOINT_NAMES,
    REQUIRED_BODIES,
    SOLE_FRAMES,
    Body,
    Frame,
    JointLimits,
    RobotTable,
    RobotTableError,
    load_robot_table,
    parse_robot_table,
)
from walking_control.robot_urdf import DEFAULT_URDF, urdf_string, write_urdf

__all__ = [
    "DATA_DIR",
    "DEFAULT_TABLE",
    "DEFAULT_URDF",
    "JOINT_NAMES",
    "REQUIRED_BODIES",
    "SOLE_FRAMES",
    "FT_FRAMES",
    "FOOT_BODIES",
    "IMU_FRAME",
    "ROOT_JOINT",
    "RobotTableError",
    "JointLimits",
    "Body",
    "Frame",
    "RobotTable",
    "parse_robot_table",
    "load_robot_table",
    "build_pinocchio_model",
    "half_sitting_joints",
    "half_sitting_q",
    "urdf_string",
    "write_urdf",
    "robot_summary",
]

ROOT_JOINT = "root_joint"


def build_pinocchio_model(table: RobotTable | None = None):
    """Pinocchio model with a free-flyer root (nq = 7 + 34, nv = 6 + 34)."""
    import pinocchio as pin

    table = table or load_robot_table()
    model = pin.Model()
    model.name = table.name
    joint_id: dict[str, int] = {}
    frame_id: dict[str, int] = {}
    jmodels = {"x": pin.JointModelRX, "y": pin.JointModelRY, "z": pin.JointModelRZ}
    for b in table.bodies:
        if b.parent is None:
            jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), ROOT_JOINT)
            parent_frame = 0
        else:
            lim = b.limits
            assert (
                lim is not None and b.axis is not None
            )  # the table gives every non-root body limits and an axis (robot_table._make_body)
            jid = model.addJoint(
                joint_id[b.parent],
                jmodels[b.axis](),
                pin.SE3(np.eye(3), b.origin),
                b.joint,
                np.array([lim.effort]),
                np.array([lim.velocity]),
                np.array([lim.lower]),
                np.array([lim.upper]),
            )
            parent_frame = frame_id[b.parent]
        joint_frame = model.addJointFrame(jid, parent_frame)
        model.appendBodyToJoint(jid, pin.Inertia(b.mass, b.com, b.inertia), pin.SE3.Identity())
        frame_id[b.name] = model.addBodyFrame(b.name, jid, pin.SE3.Identity(), joint_frame)
        joint_id[b.name] = jid
    for f in table.frames:
        model.addFrame(
            pin.Frame(f.name, joint_id[f.body], frame_id[f.body], pin.SE3(np.eye(3), f.origin), pin.FrameType.OP_FRAME)
        )
    # the free flyer: no position limits (its quaternion part is normalized anyway)
    model.lowerPositionLimit[:7] = -1e10
    model.upperPositionLimit[:7] = 1e10
    return model


def half_sitting_joints(table: RobotTable | None = None) -> np.ndarray:
    """The standard standing posture ("half-sitting"), 34 joint angles [rad]."""
    table = table or load_robot_table()
    return np.array([b.half_sitting for b in table.bodies if b.joint is not None])


def half_sitting_q(model, table: RobotTable | None = None) -> np.ndarray:
    """Configuration (nq,) in half-sitting with the base placed so that both sole
    frames are level at z = 0, their midpoint at x = y = 0."""
    import pinocchio as pin

    q = pin.neutral(model)
    q[7:] = half_sitting_joints(table)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    r = data.oMf[model.getFrameId("r_sole")]
    l = data.oMf[model.getFrameId("l_sole")]
    R_base = r.rotation.T  # base orientation that makes the soles level
    mid = 0.5 * (r.translation + l.translation)
    base = pin.SE3(R_base, -R_base @ mid)
    q[:7] = pin.SE3ToXYZQUAT(base)
    return q


def robot_summary(table: RobotTable | None = None) -> dict:
    """The figures ``softsole model`` prints (from the Pinocchio model)."""
    import pinocchio as pin

    table = table or load_robot_table()
    model = build_pinocchio_model(table)
    data = model.createData()
    q = half_sitting_q(model, table)
    com = pin.centerOfMass(model, data, q)
    pin.framesForwardKinematics(model, data, q)

    def placement(name):
        frame = model.frames[model.getFrameId(name)]
        return {
            "body": model.frames[frame.parentFrame].name,
            "origin_in_body_m": [round(float(x), 6) for x in frame.placement.translation],
            "half_sitting_world_m": [round(float(x), 6) for x in data.oMf[model.getFrameId(name)].translation],
        }

    return {
        "name": table.name,
        "total_mass_kg": round(float(pin.computeTotalMass(model)), 6),
        "nq": model.nq,
        "nv": model.nv,
        "n_actuated_joints": len(JOINT_NAMES),
        "joint_names": list(JOINT_NAMES),
        "com_height_half_sitting_m": round(float(com[2]), 6),
        "com_half_sitting_m": [round(float(x), 6) for x in com],
        "foot_size_m": {"length": table.foot_length, "width": table.foot_width},
        "ankle_height_m": table.ankle_height,
        "sole_thickness_m": table.sole_thickness,
        "frames": {name: placement(name) for name in ("r_sole", "l_sole", "r_ankle_ft", "l_ankle_ft", IMU_FRAME)},
    }
