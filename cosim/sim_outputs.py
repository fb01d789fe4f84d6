"""What ``cosim.simulation.Simulation`` gives out (a base class): the sensor readings
the controller sees (``read_sensors``) and the ground truth for metrics and logs only
(``ground_truth``), both from the exact contact at the current state (``_evaluate_now``,
cached per time).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.exudyn_robot import N_BASE
from sole_fem.gait import SIDES

if TYPE_CHECKING:
    from cosim.exudyn_robot import ExudynRobot
    from cosim.terrain import HeightField

__all__ = ["SimOutputs", "FEET"]

FEET = SIDES  # sole_fem.gait: the one list of sides


class SimOutputs:
    """Sensor readings and ground truth of the simulated robot (module docstring)."""

    # set by cosim.simulation.Simulation.__init__
    robot: ExudynRobot
    terrain: HeightField
    mbs: Any  # the exudyn MainSystem, None before the first reset
    t: float
    _qp: np.ndarray
    _pelvis_fid: int
    _body_boxes: tuple[list[str], list[int], np.ndarray]
    ffrf: Any  # (FFRFSoleConfig, modes) of the flexible soles, else None
    ffrf_soles: list  # their cosim.ffrf_sole.FlexibleSole per foot

    def _evaluate_now(self):
        """Kinematics and exact contact at the current state (cached per time)."""
        if self._cache is not None:
            return self._cache
        import pinocchio as pin

        q, v = self._state()
        R, p, vf, wf, _ = self._feet(q, v, jacobians=False)
        pin.updateFramePlacements(self.robot.model, self.robot.data)
        if self.ffrf is not None:
            res = self._ffrf_contact(R, p)
        else:
            res = self.contact.evaluate(R, p, vf, wf, update=False, linearize=False)
        self._cache = (q.copy(), v.copy(), R, p, res)
        return self._cache

    def read_sensors(self):
        """The sensors at the current time (``walking_control.sensors.SensorReadings``)."""
        if self.mbs is None:
            raise ValueError("call reset(q_joints) before read_sensors()")
        import pinocchio as pin

        q, v, R, p, res = self._evaluate_now()
        d = self.robot.data
        r = self.robot
        imu = d.oMf[self._imu_fid]
        omega = pin.getFrameVelocity(r.model, d, self._imu_fid, pin.LOCAL_WORLD_ALIGNED).angular
        ft = [(d.oMf[f].rotation, d.oMf[f].translation) for f in self._ft_fids]
        soles = [(R[k], p[k]) for k in range(2)]
        if self.encoders == "motor":  # the servo reference of the step that just ended
            qj, vj = r._pos[N_BASE:].copy(), r._vel[N_BASE:].copy()
        else:
            qj, vj = q[N_BASE:], v[N_BASE:]
        return self.sensors.read(self.t, qj, vj, imu.rotation, omega, ft, soles, res.wrench)

    def ground_truth(self) -> dict:
        """True state for metrics/logs (never for the controller). Keys: ``t`` [s],
        ``com`` (3,) [m], ``pelvis_pos`` (3,), ``pelvis_R`` (3,3), ``q`` / ``dq`` (34,),
        ``non_sole_contact`` (bool: a box corner of any non-foot body below the
        terrain), ``non_sole_bodies`` (their names), ``servo_saturated`` (number of
        torque-limited joints), and per foot ``right`` / ``left``: ``sole_pos`` (3,),
        ``sole_R`` (3,3) sole frame pose, ``force`` (3,) total contact force (world),
        ``cop`` (3,) centre of pressure on the terrain (NaN when unloaded),
        ``wrench`` (6,) at the sole frame origin (world), ``n_contacts``; with the
        flexible soles (``ffrf``, ``modal``) also ``sole_modal`` (m,): the sole's modal
        coordinates η (its deformed shape: ``cosim.ffrf_sole.output.deformed_nodes``)."""
        if self.mbs is None:
            raise ValueError("call reset(q_joints) before ground_truth()")
        import pinocchio as pin

        q, v, R, p, res = self._evaluate_now()
        r = self.robot
        d = r.data
        com = np.array(pin.centerOfMass(r.model, d, self._qp, False))
        pel = d.oMf[self._pelvis_fid]
        names, fids, corners = self._body_boxes
        H = np.array([d.oMf[f].homogeneous for f in fids])  # (B, 4, 4)
        cw = H[:, None, :3, 3] + corners @ H[:, :3, :3].transpose(0, 2, 1)  # (B, 8, 3)
        hb = self.terrain.height(cw[..., 0], cw[..., 1])
        below = (cw[..., 2] < hb).any(axis=1)
        out = {
            "t": self.t,
            "com": com,
            "pelvis_pos": np.array(pel.translation),
            "pelvis_R": np.array(pel.rotation),
            "q": q[N_BASE:].copy(),
            "dq": v[N_BASE:].copy(),
            "non_sole_contact": bool(below.any()),
            "non_sole_bodies": [nm for nm, bb in zip(names, below) if bb],
            "servo_saturated": int(self.robot.saturated.sum()),
        }
        for k, foot in enumerate(FEET):
            out[foot] = {
                "sole_pos": p[k].copy(),
                "sole_R": R[k].copy(),
                "force": res.wrench[k, 0:3].copy(),
                "cop": res.cop[k].copy(),
                "wrench": res.wrench[k].copy(),
                "n_contacts": int(res.active[k].sum()),
            }
            if self.ffrf is not None:
                out[foot]["sole_modal"] = self.ffrf_soles[k].coordinates(self.mbs)[0][7:].copy()
        return out
