"""Kinematics of ``cosim.simulation.Simulation`` (a base class): the standing placement
on the terrain (``_placement``, the module docstring's "Reset"), the sole frames' poses,
twists and Jacobians (``_feet``), the non-foot bodies' boxes (``_make_body_boxes``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.exudyn_robot import GRAVITY, N_BASE, ExudynRobot
from cosim.zyx_angles import angular_rate_map, quaternion_zyx, rotation_zyx, zyx_from_rotation

if TYPE_CHECKING:
    from cosim.soles import PointSole
    from cosim.terrain import HeightField

__all__ = ["SimKinematics", "FOOT_BODIES", "SOLE_FRAMES"]

FOOT_BODIES = ("r_foot", "l_foot")
SOLE_FRAMES = ("r_sole", "l_sole")


class SimKinematics:
    """Placement and sole-frame kinematics of the simulated robot (module docstring)."""

    # set by cosim.simulation.Simulation.__init__
    robot: ExudynRobot
    terrain: HeightField
    ffrf: Any  # (FFRFSoleConfig, modes) of the flexible soles, or None
    sole: PointSole | None
    mass: float
    _sole_fids: list[int]
    _qp: np.ndarray
    _vp: np.ndarray

    def _make_body_boxes(self):
        """Corners (8 per body) of every body's box, body frame, except the feet."""
        names, corners = [], []
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        for b in self.robot.table.bodies:
            if b.name in FOOT_BODIES:
                continue
            names.append(b.name)
            corners.append(b.com + 0.5 * signs * b.box)
        fids = [self.robot.frame_id(n) for n in names]
        return names, fids, np.array(corners)  # (B, 8, 3)

    def _placement(self, q_joints: np.ndarray, base_xy_yaw) -> np.ndarray:
        """Exudyn coordinates with both soles level on the terrain (see module doc)."""
        r = self.robot
        x0, y0, yaw = (float(v) for v in base_xy_yaw)
        q_e = r.exudyn_q_for(q_joints, [0.0, 0.0, 0.0])
        r.kinematics(q_e)
        R_sole = r.data.oMf[self._sole_fids[0]].rotation  # base = identity
        R_base = rotation_zyx(yaw, 0.0, 0.0) @ R_sole.T
        q_e[3:6] = zyx_from_rotation(R_base)
        r.kinematics(q_e)
        f_r, f_l = self._sole_fids
        mid = 0.5 * (r.data.oMf[f_r].translation + r.data.oMf[f_l].translation)
        q_e[0:3] = [x0 - mid[0], y0 - mid[1], -mid[2]]
        r.kinematics(q_e)
        # lift so that the highest terrain under any contact point is just touched
        if self.ffrf is not None:  # the foam's bottom nodes, unloaded
            modes = self.ffrf[1]
            p_sole = modes.nodes[modes.bottom]
            compression = 0.0
        else:
            assert self.sole is not None  # point soles when there are no flexible ones
            p_sole = self.sole.sub_points().reshape(-1, 3)  # every patch's sub-points
            compression = 0.5 * self.mass * GRAVITY / float(self.sole.k_n.sum())
        lift = -np.inf
        for f in self._sole_fids:
            M = r.data.oMf[f]
            pts = M.translation[:, None] + M.rotation @ p_sole.T
            h = self.terrain.height(pts[0], pts[1])
            lift = max(lift, float(np.max(h - pts[2])))
        q_e[2] += lift - compression
        return q_e

    def _state(self):
        sd = self.mbs.systemData  # the robot's node comes first (the FFRF soles after it)
        n = self.robot.n
        return np.asarray(sd.GetODE2Coordinates())[:n], np.asarray(sd.GetODE2Coordinates_t())[:n]

    def _feet(self, q_e, v_e, jacobians: bool):
        """Sole frames: R (2,3,3), p (2,3), v (2,3), w (2,3) [and Jacobians (2,6,40)
        of their world twists w.r.t. the Exudyn velocities]. Leaves Pinocchio's
        ``data`` at this state (frames placements and velocities)."""
        import pinocchio as pin

        r = self.robot
        model, data = r.model, r.data
        yaw, pitch, roll = q_e[3:6].tolist()
        Rb = rotation_zyx(yaw, pitch, roll)
        RT = Rb.T
        RTE = RT @ angular_rate_map(yaw, pitch)
        qp = self._qp
        qp[0:3] = q_e[0:3]
        qp[3:7] = quaternion_zyx(yaw, pitch, roll)
        qp[7:] = q_e[N_BASE:]
        lwa = pin.LOCAL_WORLD_ALIGNED
        R = np.empty((2, 3, 3))
        p = np.empty((2, 3))
        if jacobians:
            # one kinematics pass: placements + Jacobians; twists = J @ v_e
            pin.computeJointJacobians(model, data, qp)
            J = np.empty((2, 6, r.n))
            for k, f in enumerate(self._sole_fids):
                M = pin.updateFramePlacement(model, data, f)
                R[k] = M.rotation
                p[k] = M.translation
                J[k] = pin.getFrameJacobian(model, data, f, lwa)
            # Pinocchio's base velocity (pelvis frame) -> Exudyn's base rates
            J[:, :, 0:3] = J[:, :, 0:3] @ RT
            J[:, :, 3:6] = J[:, :, 3:6] @ RTE
            tw = J @ v_e
            return R, p, tw[:, 0:3], tw[:, 3:6], J
        vp = self._vp
        vp[0:3] = RT @ v_e[0:3]
        vp[3:6] = RTE @ v_e[3:6]
        vp[6:] = v_e[N_BASE:]
        pin.forwardKinematics(model, data, qp, vp)
        v = np.empty((2, 3))
        w = np.empty((2, 3))
        for k, f in enumerate(self._sole_fids):
            M = pin.updateFramePlacement(model, data, f)
            R[k] = M.rotation
            p[k] = M.translation
            tw = pin.getFrameVelocity(model, data, f, lwa)
            v[k] = tw.linear
            w[k] = tw.angular
        return R, p, v, w, None
