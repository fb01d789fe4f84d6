"""The exact flexible sole (``--sole ffrf``): the FEM foam as an Exudyn
``ObjectFFRFreducedOrder`` body, built through ``FEMinterface`` from sole_fem's
mesh, M, K and the mode basis of :mod:`cosim.ffrf_sole.modes`.

The body carries the full floating-frame-of-reference equations of the reduced
foam (state-dependent mass matrix coupling the frame's motion and the modes,
quadratic velocity terms, deformation-dependent inertia), with K = diag(ω²) and the
stiffness-proportional damping ``D = c_s K`` on the modes. Exudyn has no analytic
Jacobian for it and differentiates it numerically: 2 (7 + m) evaluations of its
O(m²) equations, ~34 ms per sole at 93 modes; :mod:`cosim.ffrf_sole.jacobian`
keeps that part and swaps only the contact's share when the contact set changes.
"""

from __future__ import annotations

import numpy as np

from cosim.ffrf_sole.base import FlexibleSole
from cosim.ffrf_sole.config import GRAVITY


class FFRFSole(FlexibleSole):
    """One sole as an Exudyn ``ObjectFFRFreducedOrder`` plus its terrain contact
    (usage: :class:`cosim.ffrf_sole.base.FlexibleSole`)."""

    kind = "ffrf"

    def add_to(self, mbs, position, rotation=None, gravity=(0.0, 0.0, -GRAVITY)):
        """Add the sole with its frame (top-face centre) at ``position`` (world, m) and
        orientation ``rotation`` (3×3, default identity). Returns the rigid-node marker
        (``MarkerNodeRigid``)."""
        from exudyn.FEM import ObjectFFRFreducedOrderInterface

        from sole_fem.export import to_fem_interface

        position, R0 = self._check_pose(position, rotation)
        m = self.modes
        if m.mats is None:
            raise ValueError("the mode basis lacks its assembled FEM (SoleModes.mats): build it with build_modes")
        fem = to_fem_interface(m.mats)  # nodes, hexahedra, surface, M, K, node sets
        fem.modeBasis = {"matrix": m.Phi, "type": "HCBmodes"}
        fem.eigenValues = m.omega2
        cms = ObjectFFRFreducedOrderInterface(fem)
        cms.AddObjectFFRFreducedOrder(
            mbs,
            positionRef=list(position),
            rotationMatrixRef=R0.tolist(),
            stiffnessProportionalDamping=self.cfg.stiffness_damping,
            gravity=list(gravity),
            color=[0.2, 0.4, 0.9, 1.0],
            name=self.name,
        )
        self.cms = cms
        self.node_rigid = cms.nRigidBody
        self.node_modal = cms.nGenericODE2
        self.object = cms.oFFRFreducedOrder
        self._add_contact_object(mbs, np.zeros(7 + m.n_modes))  # the body has the mass
        return self.marker
