"""The simulated robot's joint servos: their gains and their interpolated targets.

Servos (HRP-4 is position controlled). Each actuated joint is a stiff PD servo
computed in C++ by the kinematic tree (``jointPControlVector``,
``jointDControlVector``, targets in ``jointPositionOffsetVector`` /
``jointVelocityOffsetVector``):

    tau_i = Kp_i (q_ref_i - q_i) + Kd_i (dq_ref_i - dq_i)

with, by default (:class:`ServoGains`),

- ``Kp_i = effort_i / full_torque_error`` with ``full_torque_error = 0.01 rad``:
  the servo reaches its torque limit at a 0.01 rad (0.57 deg) tracking error. This
  ``Kp`` is also the robot's finite joint stiffness (servo + harmonic drive
  flexibility lumped into one spring); e.g. knee 15000 N·m/rad, hip roll
  10000 N·m/rad, ankle roll 6000 N·m/rad. Where the number comes from (an
  estimate, not HRP-4 data): a stiff position servo behind a harmonic drive is
  about as stiff as the drive itself, and harmonic-drive component sets of the
  sizes a 39 kg humanoid's legs use (14–25) have torsional stiffnesses of roughly
  5e3–3e4 N·m/rad. The walks are sensitive to it: with ``0.05 rad`` (knee
  3000 N·m/rad, the first default) the ankle-roll servos deflect ~24 mrad as the
  weight moves in double support and the ``open_loop`` mode falls on flat ground
  with the bed sole; it walks from ``0.01 rad`` on and falls at ``0.02 rad``
  (measured with ``paper_flat``, see ``docs/cosim.md``). The value was chosen from
  the drive stiffness above, and the sensitivity is reported, not hidden;
- ``Kd_i = 2 * damping_ratio * sqrt(Kp_i * I_i)``, ``damping_ratio = 1``, with
  ``I_i`` the inertia about the joint axis (half-sitting) of what the joint moves:
  its subtree for the upper body, and for hip, knee and ankle joints the larger of
  the foot side and the body side (in stance the ankle moves the whole robot,
  ~23 kg·m²). Critically damped on that load (e.g. knee Kd = 340, ankle pitch
  430 N·m·s/rad): with the foot-side inertia only, the body's sway on the
  compliant ankles and foam (~1.3 Hz) was left with a damping ratio of ~0.005.
  Such a servo follows a commanded velocity within ~30 ms: commands should be
  continuous (a 200 Hz controller's are).

The commanded targets are interpolated linearly over each control period
(:class:`ServoTargets`), with the matching velocity feed-forward. The torque limits
are applied per integration step by
:meth:`cosim.exudyn_robot.ExudynRobot.servo_step`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from walking_control.robot_table import RobotTable

__all__ = ["ServoGains", "ServoTargets", "joint_axis_inertias"]


@dataclass
class ServoGains:
    """PD servo gains (see the module docstring for the formulas).

    full_torque_error: joint error [rad] at which a servo's P term reaches the
        joint's torque limit; ``Kp = effort / full_torque_error``.
    damping_ratio: ``Kd = 2 * damping_ratio * sqrt(Kp * M_ii)`` (dimensionless).
    torque_limits: apply the table's effort limits (per-step clamp).
    velocity_feedforward: feed the target velocity (from the interpolated targets)
        to the D term; otherwise the D term damps towards zero velocity.
    """

    full_torque_error: float = 0.01
    damping_ratio: float = 1.0
    torque_limits: bool = True
    velocity_feedforward: bool = True

    def __post_init__(self):
        if not (np.isfinite(self.full_torque_error) and self.full_torque_error > 0):
            raise ValueError(f"full_torque_error must be a positive angle in rad, got {self.full_torque_error!r}")
        if not (np.isfinite(self.damping_ratio) and self.damping_ratio >= 0):
            raise ValueError(f"damping_ratio must be a non-negative number, got {self.damping_ratio!r}")


class ServoTargets:
    """Servo references between two controller ticks.

    A new command ``q_cmd`` given at time ``t0`` for a control period ``T`` is
    reached linearly at ``t0 + T`` starting from the previous command (one period of
    delay, as a motor driver that interpolates its 200 Hz set-points); the velocity
    reference is the slope ``(q_cmd - q_prev) / T``.
    """

    def __init__(self, q0: np.ndarray):
        self.q_prev = np.array(q0, dtype=float)
        self.q_cmd = np.array(q0, dtype=float)
        self.t0 = 0.0
        self.period = 1.0

    def command(self, q_cmd: np.ndarray, t0: float, period: float) -> None:
        self.q_prev = self.reference(t0)[0]
        self.q_cmd = np.array(q_cmd, dtype=float)
        self.t0 = float(t0)
        self.period = float(period)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(q_ref, dq_ref) at time t [rad, rad/s]."""
        s = (t - self.t0) / self.period
        if s >= 1.0:
            return self.q_cmd.copy(), np.zeros_like(self.q_cmd)
        s = max(s, 0.0)
        dq = (self.q_cmd - self.q_prev) / self.period
        return self.q_prev + s * (self.q_cmd - self.q_prev), dq


def joint_axis_inertias(model, data, table: RobotTable, q_joints: np.ndarray) -> np.ndarray:
    """Inertia [kg·m²] about each joint axis in posture ``q_joints``: of the
    bodies the joint moves relative to the pelvis (its subtree); for the leg
    joints (hip, knee, ankle) the larger of that and the rest of the robot,
    which the joint moves when its foot stands on the ground. ``model`` / ``data``:
    the Pinocchio model of ``table`` (the poses) and its data; ``q_joints`` (34,) [rad]."""
    import pinocchio as pin

    q = pin.neutral(model)
    q[7:] = q_joints
    pin.framesForwardKinematics(model, data, q)
    bodies = table.bodies
    names = [b.name for b in bodies]
    parent = {b.name: b.parent for b in bodies}
    unit = {"x": 0, "y": 1, "z": 2}
    pose = {b.name: data.oMf[model.getFrameId(b.name)] for b in bodies}

    def about_axis(b, o, a):
        M = pose[b.name]
        c = M.translation + M.rotation @ b.com
        d = c - o
        d_perp = d - (d @ a) * a
        return b.mass * (d_perp @ d_perp) + a @ (M.rotation @ b.inertia @ M.rotation.T) @ a

    out = np.empty(len(bodies) - 1)
    for j, b in enumerate(bodies[1:]):
        assert (
            b.axis is not None and b.joint is not None
        )  # the robot table gives every non-root body a joint, an axis and limits
        M = pose[b.name]
        a = M.rotation[:, unit[b.axis]]
        o = M.translation
        sub = set()
        for n in names:
            k: str | None = n
            while k is not None and k != b.name:
                k = parent[k]
            if k == b.name:
                sub.add(n)
        inside = sum(about_axis(x, o, a) for x in bodies if x.name in sub)
        outside = sum(about_axis(x, o, a) for x in bodies if x.name not in sub)
        leg = any(t in b.joint for t in ("HIP", "KNEE", "ANKLE"))
        out[j] = max(inside, outside) if leg else inside
    return out
