"""The flexible sole: the FEM foam as an Exudyn body with modal coordinates, in
contact with a terrain height field. Two kinds:

- ``ffrf`` (:class:`FFRFSole`, :mod:`.body`): the exact floating-frame-of-reference
  body, Exudyn's ``ObjectFFRFreducedOrder``;
- ``modal`` (:class:`ModalSole`, :mod:`.modal`): a rigid body plus linear modal
  coordinates from the same modes, mass and inertia, without the FFRF inertial
  coupling of the 0.12 kg foam (its docstring lists the dropped terms and their
  measured size).

Frames and units (SI, radians). The sole's reference frame is the foot's sole frame:
origin at the centre of the foam's top face (where it is bonded to the rigid foot),
x forward, y left, z up; the foam occupies z ∈ [−H, 0] in that frame (the mesh of
:func:`sole_fem.mesh.box_mesh`). The frame's rigid node therefore *is* the sole
frame, and the foot is joined to it rigidly (a ``GenericJoint`` on
``MarkerNodeRigid`` of the rigid node: ~5× cheaper than averaging the top nodes).

Mode basis (:mod:`.modes`; all with the top face clamped to the frame, so the frame
carries the rigid motion and the top stays bonded to the foot):

1. Hurty–Craig–Bampton modes for the top interface: Exudyn's
   ``FEMinterface.ComputeHurtyCraigBamptonModes([top], n_eig, RBE2)``; with one
   interface and ``excludeRigidBodyMotion`` these are the fixed-top normal modes
   (bottom free; ~300 Hz for the default sole).
2. Static attachment modes for the bottom: the top clamped, the bottom's in-plane
   motion held to an in-plane rigid motion (what a sticking ground imposes), and (a)
   the 3 in-plane constraint modes (unit bottom translation x, y and spin about z)
   and (b) one unit normal load per bottom *patch* (``px × py`` patches, the load
   spread over the patch's bottom nodes by their tributary areas).

   Why the bottom is held in-plane: interface modes alone are ~10× too stiff in
   compression; plain unit-load attachment modes with a free bottom, in contact with
   a penalty at every bottom node, still lock (K_zz 1.27× and the tilt stiffness ~2×
   too high with 231 modes): the penalty enforces nodal stick that the basis cannot
   represent. With stick, the bottom's in-plane displacement in the frame is exactly
   an in-plane rigid motion (small rotations), so holding it makes the 3 constraint
   modes exact, and the normal problem becomes one load per patch.

The basis is Ritz-orthogonalised (reduced M = I, K diagonal).

Contact (:mod:`.contact`, compiled per-patch work in :mod:`.kernels` and
:mod:`.patch_kernel`): one contact
point per bottom patch, the patch's penetration integrated over its area (the shared
``cosim.patch_quadrature`` rule; the terrain under the patches: :mod:`.patch_terrain`),
penalty normal law and stick-anchor Coulomb friction, linearized once per time step
and handed to Exudyn as the K, D and force vector of an ``ObjectGenericODE2``
(:mod:`.base`). The Newton matrix with the FFRF
body: :mod:`.jacobian`.

Modules: :mod:`.config` (parameters), :mod:`.modes` (basis, mass properties, reduced
plate stiffness), :mod:`.kinematics` (Euler parameters), :mod:`.contact`, :mod:`.patch_terrain`,
:mod:`.kernels`, :mod:`.patch_kernel` (the patch-area integral), :mod:`.base` (what both kinds share in Exudyn), :mod:`.body`
(ffrf), :mod:`.modal` (modal), :mod:`.jacobian` (the contact-swap Newton matrix),
:mod:`.output` (VTK / PVD), :mod:`.rig` (a one-sole rig), and three studies with a
command line each: :mod:`.convergence` (modes against the full FEM, ``python -m
cosim.ffrf_sole``), :mod:`.gravel_convergence` (the contact in the terrain sampling),
:mod:`.dropped_terms` (what the modal sole leaves out, along a walk).

Status (measured; ``tests/test_ffrf_*.py``, ``benchmarks/bench_ffrf.py``,
``data/results/``): on flat ground the rig (one sole under a 19.5 kg block) carries
the load to 0.1 %, compresses within 10 % of the neo-Hookean contact FEM, pitches
within 10 % of it under a 2 cm CoP offset and holds a 10 %-of-weight shear with no
creep; the modal sole matches the FFRF body there to ~1e-4. With the robot
(``cosim.simulation``, ``sole="ffrf"`` or ``"modal"``) ``paper_flat`` and
``paper_gravel`` walk in closed loop.
"""

import sys as _sys

_sys.exudynFast = True  # type: ignore[attr-defined]  # a flag exudyn reads from sys (1.6-1.8x faster Exudyn; set before exudyn is first imported)

from cosim.ffrf_sole.base import FlexibleSole  # noqa: E402
from cosim.ffrf_sole.body import FFRFSole  # noqa: E402
from cosim.ffrf_sole.config import GRAVITY, FFRFSoleConfig  # noqa: E402
from cosim.ffrf_sole.contact import ContactState, PatchContact  # noqa: E402
from cosim.ffrf_sole.convergence import mode_convergence, write_convergence  # noqa: E402
from cosim.ffrf_sole.kinematics import ep_glocal, ep_rotation  # noqa: E402
from cosim.ffrf_sole.modal import ModalSole  # noqa: E402
from cosim.ffrf_sole.modes import SoleModes, build_modes, reduced_plate_stiffness  # noqa: E402
from cosim.ffrf_sole.output import write_pvd  # noqa: E402
from cosim.ffrf_sole.rig import SOLE_CLASSES, RigResult, SoleRig, sole_class  # noqa: E402

__all__ = [
    "FFRFSoleConfig",
    "GRAVITY",
    "SoleModes",
    "build_modes",
    "reduced_plate_stiffness",
    "mode_convergence",
    "write_convergence",
    "ContactState",
    "PatchContact",
    "FlexibleSole",
    "FFRFSole",
    "ModalSole",
    "SoleRig",
    "RigResult",
    "SOLE_CLASSES",
    "sole_class",
    "ep_rotation",
    "ep_glocal",
    "write_pvd",
]
