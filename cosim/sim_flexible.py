"""The flexible soles of ``cosim.simulation.Simulation`` (``sole="ffrf"`` or
``"modal"``, ``cosim.ffrf_sole``): their configuration and mode basis, one sole per foot
bonded to the foot link, their contact for the sensors and ground truth, and their
deformed meshes as VTK files (a base class of the Simulation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.sim_kinematics import SOLE_FRAMES
from sole_fem.gait import SIDES as FEET

if TYPE_CHECKING:
    from cosim.exudyn_robot import ExudynRobot
    from cosim.terrain import HeightField

__all__ = ["FlexibleSoles", "FlexibleContact", "flexible_sole_config", "flexible_sole_model", "patch_grid"]


def patch_grid(value) -> tuple:
    """``ffrf_patches`` checked: two integers >= 1 (patches along x and y)."""
    try:
        px, py = (int(v) for v in value)
        ok = all(float(v) == int(v) for v in value) and px >= 1 and py >= 1
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"ffrf_patches must be two integers >= 1 (patches along x and y), got {value!r}")
    return px, py


@dataclass
class FlexibleContact:
    """The flexible soles' contact of both feet (the fields of
    ``cosim.point_contact.PointContactResult`` the outputs read): wrench (2, 6) at the
    sole-frame origin, world axes; cop (2, 3); active (2, P) patches in contact."""

    wrench: np.ndarray
    cop: np.ndarray
    active: np.ndarray


def flexible_sole_config(ffrf_patches, stiffness_scale: float, flat: bool = True):
    """The flexible soles' ``FFRFSoleConfig``: on ``ffrf_patches`` (px, py) patches
    (coarser than ``max_pitch`` on ``flat`` ground only; None: the default grid), the
    foam's modulus scaled by ``stiffness_scale``."""
    from cosim.ffrf_sole import FFRFSoleConfig

    cfg = FFRFSoleConfig()
    if ffrf_patches is not None:
        px, py = patch_grid(ffrf_patches)
        pitch = max(cfg.length / px, cfg.width / py)
        if pitch > cfg.max_pitch and not flat:
            raise ValueError(
                f"ffrf_patches {px} x {py} has a {pitch * 1e3:.1f} mm pitch, coarser than "
                f"{cfg.max_pitch * 1e3:.0f} mm: allowed on flat ground only (on rough "
                "terrain a stone could fall between contact points)"
            )
        cfg = FFRFSoleConfig(patches=(px, py), max_pitch=max(cfg.max_pitch, pitch))
    if stiffness_scale != 1.0:
        from dataclasses import replace

        cfg = replace(cfg, E=cfg.E * stiffness_scale)
    return cfg


def flexible_sole_model(terrain, ffrf_patches, stiffness_scale: float) -> tuple:
    """``(FFRFSoleConfig, modes)`` of the flexible soles on ``terrain``
    (:func:`flexible_sole_config`): one mode basis for both feet."""
    from cosim.ffrf_sole import build_modes

    cfg = flexible_sole_config(ffrf_patches, stiffness_scale, flat=terrain.flat)
    return cfg, build_modes(cfg)  # one mode basis for both feet


class FlexibleSoles:
    """The flexible-sole methods of the Simulation (module docstring)."""

    # set by cosim.simulation.Simulation.__init__
    robot: ExudynRobot
    terrain: HeightField
    ffrf: Any  # (FFRFSoleConfig, modes), see flexible_sole_model
    sole_kind: str
    mbs: Any  # the exudyn MainSystem
    _sole_fids: list[int]

    def _add_ffrf_soles(self, mbs, q0: np.ndarray) -> None:
        """One flexible sole per foot at the foot's sole frame, bonded to the foot link
        by a rigid joint (an FFRF body, or the modal sole's own rigid body)."""
        import exudyn.itemInterface as eii

        from cosim.ffrf_sole import sole_class

        r = self.robot
        r.kinematics(q0)
        cfg, modes = self.ffrf
        frames = {f.name: f for f in r.table.frames}
        self.ffrf_soles = []
        for k, (foot, frame) in enumerate(zip(FEET, SOLE_FRAMES)):
            M = r.data.oMf[self._sole_fids[k]]
            sole = sole_class(self.sole_kind)(cfg, modes=modes, ground=self.terrain, name=f"{foot}_sole")
            sole.add_to(mbs, np.array(M.translation), np.array(M.rotation))
            fr = frames[frame]
            marker = mbs.AddMarker(
                eii.MarkerKinematicTreeRigid(
                    objectNumber=r.object,
                    linkNumber=r.link_of_body[fr.body],
                    localPosition=[float(v) for v in fr.origin],
                )
            )
            sole.attach(mbs, marker)
            self.ffrf_soles.append(sole)

    def _ffrf_contact(self, R, p):
        """The flexible soles' contact now (``FlexibleContact``)."""
        W = np.empty((2, 6))
        cop = np.empty((2, 3))
        active = []
        for k, sole in enumerate(self.ffrf_soles):
            W[k], cop[k], act = sole.ground_contact(p[k], self.mbs)
            active.append(act)
        return FlexibleContact(wrench=W, cop=cop, active=np.array(active))

    def write_sole_vtk(self, folder, index: int) -> list:
        """Write each FFRF sole's deformed mesh now as ``<folder>/<foot>_sole_<index>.vtu``
        (world coordinates; point data: displacement in the sole frame and in world
        axes), atomically. Returns the paths. Only with ``sole="ffrf"`` or ``"modal"``."""
        import os

        if self.ffrf is None or not self.ffrf_soles:
            raise ValueError("write_sole_vtk needs sole='ffrf' or 'modal' and a reset() simulation")
        os.makedirs(folder, exist_ok=True)
        return [
            sole.write_vtk(os.path.join(os.fspath(folder), f"{foot}_sole_{int(index):06d}.vtu"), self.mbs)
            for foot, sole in zip(FEET, self.ffrf_soles)
        ]
