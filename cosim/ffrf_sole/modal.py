"""The modal sole (``--sole modal``): the FEM foam as a rigid body plus linear modal
coordinates — the same mode basis, mass, inertia and patch contact as the exact FFRF
body (:mod:`cosim.ffrf_sole.body`), without the FFRF inertial coupling.

Model. The sole frame is an Exudyn rigid body (``NodeRigidBodyEP`` +
``ObjectRigidBody``) with the undeformed foam's mass m, centre of mass χ and inertia
J̄ about the frame origin, all from the FEM's consistent mass matrix
(:meth:`~cosim.ffrf_sole.modes.SoleModes.rigid_mass_properties`, the integrals the
FFRF body uses), and gravity on it. The modal coordinates η (``NodeGenericODE2``)
obey, in the sole frame,

    η̈ + c_s Ω² η̇ + Ω² η = Φ̄ᵀ Rᵀ f_contact + Ψᵀ Rᵀ g,

M_ηη = I, K = Ω² = diag(ω²), D = c_s K (as in the FFRF body), loaded by the same
patch forces through the same patch modes Φ̄ and by gravity (Ψ = Nᵀ M Φ, N the unit
rigid translations; evaluated with the step-start rotation R, in the step's force
vector). The constant M, K, D are a sparse ``ObjectGenericODE2`` on η; the contact's
is the one of :mod:`cosim.ffrf_sole.base`.

What the FFRF equations have and this model drops (Zwölfer & Gerstmayr's nodal
FFRF with modal reduction; node positions x̄ + Φ η in the frame, ω the frame's
angular velocity, u = Φ η):

1. the inertial coupling of frame and modes: in the η equations the modal load of
   the frame's acceleration field, Φᵀ M [Rᵀ p̈ + ω̇ × (x̄ + u)] (the translational
   part −Ψᵀ Rᵀ p̈ and the rotational part −(M_θη)ᵀ ω̇), and its reaction on the frame,
   R Ψ η̈ and M_θη η̈ in the force and moment equations;
2. the quadratic velocity terms on the modes: Φᵀ M [ω × (ω × (x̄ + u)) + 2 ω × u̇]
   (centrifugal and Coriolis), and their counterparts on the frame;
3. the deformation dependence of the frame's inertia: the first moment m χ + Ψ η and
   the inertia tensor J(η) (J̄ + O(η) + O(η²)), and with them gravity's moment on
   the deformed foam.

Why they are small: every dropped term is an inertial force of the 0.12 kg foam
(0.3 % of the robot's mass per foot), driven by the foot's motion (accelerations of a
few m/s², angular rates of a few rad/s) or by the deformation (u ≲ 0.5 mm against
the 0.22 m sole), while the modes are loaded by the ground's 190–400 N per foot.
Measured along the whole paper walks, closed loop (``python -m
cosim.ffrf_sole.dropped_terms``: Exudyn's own FFRF residual at the modal sole's state
and accelerations minus the modal one; ``data/results/modal_dropped_terms.md``): on a
loaded foot the dropped modal forces are 1.7–1.9e-4 (rms) and at most 3.9e-3 of the
elastic forces Ω² η on flat ground, 0.8–1.0e-4 and 2.4e-3 on gravel; on the frame the
dropped force stays below 1.6 N and the moment below 0.15 N m (heel strikes). On the
one-sole rig the modal sole's compression, tilt and forces are those of the FFRF body
to 1e-4 (``tests/test_ffrf_modal.py``).

Cost: the rigid body has a cheap Jacobian and the modal block is constant (a
separate sparse ``ObjectGenericODE2``), so the Newton matrix costs about what the
robot's does (no numerical differentiation of an FFRF body: ~30 ms per sole at 93
modes; ``benchmarks/bench_ffrf.py``).
"""

from __future__ import annotations

import numpy as np

from cosim.ffrf_sole.base import FlexibleSole
from cosim.ffrf_sole.config import GRAVITY
from cosim.ffrf_sole.kinematics import ep_rotation


class ModalSole(FlexibleSole):
    """One sole as a rigid body plus linear modal coordinates, with the patch contact
    of :mod:`cosim.ffrf_sole.contact` (model: the module docstring; usage:
    :class:`cosim.ffrf_sole.base.FlexibleSole`)."""

    kind = "modal"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        m = self.modes
        self._psi = m.translation_participation()  # (3, m)
        self.gravity = np.zeros(3)

    # ------------------------------------------------------------- building
    def add_to(self, mbs, position, rotation=None, gravity=(0.0, 0.0, -GRAVITY)):
        """Add the sole with its own rigid body, frame (top-face centre) at ``position``
        (world, m) and orientation ``rotation`` (3×3, default identity). Returns the
        rigid-node marker (``MarkerNodeRigid``) to :meth:`attach` the foot to."""
        import exudyn as exu
        from exudyn.rigidBodyUtilities import RigidBodyInertia

        position, R0 = self._check_pose(position, rotation)
        mass, com, J = self.modes.rigid_mass_properties()
        self.gravity = np.asarray(gravity, float)
        # inertia about the reference point (the sole-frame origin), Euler parameters
        # as the FFRF body's frame node has
        self.body = mbs.CreateRigidBody(
            inertia=RigidBodyInertia(mass=mass, inertiaTensor=J, com=com),
            nodeType=exu.NodeType.RotationEulerParameters,
            referencePosition=list(position),
            referenceRotationMatrix=R0.tolist(),
            gravity=list(self.gravity),
            name=f"{self.name}_body",
            show=False,
        )
        self.node_rigid = int(mbs.GetObject(self.body)["nodeNumber"])
        self._add_modes(mbs)
        self._add_contact_object(mbs, np.zeros(7 + self.modes.n_modes))
        return self.marker

    def _add_modes(self, mbs) -> None:
        """The modal node and its constant M = I, K = Ω², D = c_s Ω² (sparse, diagonal:
        Exudyn's numerical Jacobian of it is m cheap evaluations)."""
        import exudyn as exu
        import exudyn.itemInterface as eii

        m = self.modes
        nm = m.n_modes
        self.node_modal = mbs.AddNode(
            eii.NodeGenericODE2(
                name=f"{self.name}_modes",
                referenceCoordinates=[0.0] * nm,
                initialCoordinates=[0.0] * nm,
                initialCoordinates_t=[0.0] * nm,
                numberOfODE2Coordinates=nm,
            )
        )

        def diag(values):
            mc = exu.MatrixContainer()
            mc.SetWithSparseMatrix([[i, i, float(v)] for i, v in enumerate(values)], nm, nm, useDenseMatrix=False)
            return mc

        w2 = np.asarray(m.omega2, float)
        self.modal_object = mbs.AddObject(
            eii.ObjectGenericODE2(
                name=f"{self.name}_modal",
                nodeNumbers=[self.node_modal],
                massMatrix=diag(np.ones(nm)),
                stiffnessMatrix=diag(w2),
                dampingMatrix=diag(self.cfg.stiffness_damping * w2),
                visualization=eii.VObjectGenericODE2(show=False),
            )
        )

    # ------------------------------------------------------------ per step
    def _extra_force(self, q) -> np.ndarray:
        """Gravity on the modes, Ψᵀ Rᵀ g, with the step-start rotation."""
        f = np.zeros(7 + self.modes.n_modes)
        if self.gravity @ self.gravity != 0.0:
            f[7:] = self._psi.T @ (ep_rotation(q[3:7]).T @ self.gravity)
        return f
