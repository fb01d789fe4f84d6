"""What both flexible-sole kinds share once in an Exudyn system: the per-step
contact hand-over, the bond to the foot, state access and the deformed shape.

A sole has two Exudyn nodes, the sole frame (``NodeRigidBodyEP``: position and
Euler parameters, the frame at the centre of the foam's top face) and the modal
coordinates η (``NodeGenericODE2``), and one ``ObjectGenericODE2`` on both nodes
that carries the step's linearized contact: its K, D and force vector are set at
the start of every step (:meth:`FlexibleSole.pre_step`). Its
``jacobianUserFunction`` returns only the part of the Jacobian that is not in its
K and D — none, so a zero matrix: Exudyn adds K and D itself (returning them would
count them twice), and without the user function it differentiates the object
numerically (2 (7 + m) evaluations of a dense (7 + m)² product per Jacobian). Its
mass matrix is stored sparse (the FFRF body carries its own mass; the modal sole's
modal mass sits in a separate constant object).
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from cosim.ffrf_sole.config import FFRFSoleConfig
from cosim.ffrf_sole.contact import ContactState, PatchContact
from cosim.ffrf_sole.kinematics import cross_rows, ep_rotation
from cosim.ffrf_sole.modes import SoleModes, build_modes
from cosim.ffrf_sole.output import deformed_nodes


class FlexibleSole:
    """Base of :class:`~cosim.ffrf_sole.body.FFRFSole` and
    :class:`~cosim.ffrf_sole.modal.ModalSole` (see the module docstring).

    Usage: ``sole = Kind(cfg, ground=...)``; ``sole.add_to(mbs, position, rotation)``
    (before ``mbs.Assemble()``), ``sole.attach(mbs, foot_marker)``, and call
    ``sole.pre_step(mbs, h)`` at the start of every step.
    """

    #: the ``--sole`` name of the kind
    kind = ""
    #: the exudyn nodes of the sole (set by the kind's ``add_to``)
    node_rigid: int
    node_modal: int

    def __init__(
        self, cfg: FFRFSoleConfig | None = None, modes: SoleModes | None = None, ground=None, name: str = "sole"
    ):
        from sole_fem.ground import FlatGround

        self.cfg = cfg or FFRFSoleConfig()
        self.modes = modes if modes is not None else build_modes(self.cfg)
        self.ground = ground if ground is not None else FlatGround()
        self.name = str(name)
        self.contact: PatchContact = None  # type: ignore[assignment]  # built by add_to (_add_contact_object)
        self.mbs: Any = None  # the exudyn MainSystem, once added
        self.t_pre_step = 0.0  # wall time in pre_step, s
        self.step_size = 1e-3  # s, the step the linearized contact predicts over
        self.n_set_changes = 0  # steps whose contact set (active / slipping) changed
        self._last_set: tuple[np.ndarray, np.ndarray] | None = None  # (active, slipping)
        self.set_changed = False  # did the last pre_step change the contact set?

    # ------------------------------------------------------------- building
    @staticmethod
    def _check_pose(position, rotation):
        position = np.asarray(position, float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise ValueError(f"sole position must be 3 finite numbers (m), got {position!r}")
        R0 = np.eye(3) if rotation is None else np.asarray(rotation, float)
        if R0.shape != (3, 3) or not np.allclose(R0 @ R0.T, np.eye(3), atol=1e-8):
            raise ValueError("sole rotation must be a 3x3 rotation matrix")
        return position, R0

    def _add_contact_object(self, mbs, mass_diagonal) -> None:
        """The contact ``ObjectGenericODE2`` on [rigid node, modal node] with the
        diagonal mass matrix ``mass_diagonal`` (7 + m,), stored sparse (K, D and the
        force vector are set in every pre_step) and the sole-frame marker."""
        import exudyn as exu
        import exudyn.itemInterface as eii

        m = self.modes
        ref = np.asarray(mbs.GetNodeParameter(self.node_rigid, "referenceCoordinates"), float)
        self.q_ref = np.concatenate([ref, np.zeros(m.n_modes)])
        self.contact = PatchContact(m, self.cfg, self.ground)
        nq = 7 + m.n_modes
        Z = np.zeros((nq, nq))
        self._zero_jacobian = Z

        def uf_jacobian(mbs_, t, item, q, q_t, f_q, f_qt):
            return Z  # the constant K, D are added by Exudyn; nothing else depends on q

        # sparse: Exudyn rebuilds the system mass matrix at every Newton iteration, and
        # a dense (7 + m)² block would add (7 + m)² triplets each time
        md = np.asarray(mass_diagonal, float)
        nz = np.flatnonzero(md)
        triplets = [[int(i), int(i), float(md[i])] for i in nz] or [[0, 0, 0.0]]
        M = exu.MatrixContainer()
        M.SetWithSparseMatrix(triplets, nq, nq, useDenseMatrix=False)
        self.contact_object = mbs.AddObject(
            eii.ObjectGenericODE2(
                name=f"{self.name}_contact",
                nodeNumbers=[self.node_rigid, self.node_modal],
                massMatrix=M,
                stiffnessMatrix=Z,
                dampingMatrix=Z,
                forceVector=[0.0] * nq,
                jacobianUserFunction=uf_jacobian,
                visualization=eii.VObjectGenericODE2(show=False),
            )
        )
        self.marker = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=self.node_rigid))
        self.mbs = mbs

    def attach(self, mbs, foot_marker) -> int:
        """Bond the sole's top to the foot: a rigid ``ObjectJointGeneric`` between
        ``foot_marker`` (a rigid marker at the foot's sole frame, e.g.
        ``MarkerBodyRigid`` or ``MarkerKinematicTreeRigid``) and the sole frame.
        Returns the joint's object number."""
        import exudyn.itemInterface as eii

        if self.mbs is None:
            raise ValueError("add the sole to the system (add_to) before attaching it")
        self.joint = mbs.AddObject(
            eii.ObjectJointGeneric(
                markerNumbers=[foot_marker, self.marker],
                constrainedAxes=[1] * 6,
                visualization=eii.VObjectJointGeneric(show=False),
            )
        )
        return self.joint

    @property
    def mass(self) -> float:
        """The foam's mass, kg."""
        return self.modes.rigid_mass_properties()[0]

    # ------------------------------------------------------------ per step
    def _extra_force(self, q) -> np.ndarray | None:
        """Generalized force the kind adds to the step's force vector (or None)."""
        return None

    def pre_step(self, mbs=None, h: float | None = None) -> ContactState:
        """Call once at the start of every step (of length ``h`` s, default
        ``step_size``): the anchor update of the tangential law and the step's
        linear contact force. Returns the contact state at the step start."""
        t0 = time.perf_counter()
        mbs = mbs or self.mbs
        q, q_t = self.coordinates(mbs)
        h = self.step_size if h is None else float(h)
        Q0, K, D = self.contact.step(q, q_t, h)
        self.contact_stiffness = K
        qn = q - self.q_ref  # the nodes' ODE2 coordinates
        f = Q0 + K @ qn + D @ q_t
        extra = self._extra_force(q)
        if extra is not None:
            f += extra
        obj = self.contact_object
        mbs.SetObjectParameter(obj, "stiffnessMatrix", K)
        mbs.SetObjectParameter(obj, "dampingMatrix", D)
        mbs.SetObjectParameter(obj, "forceVector", f)
        self._note_contact_set()
        self.t_pre_step += time.perf_counter() - t0
        assert self.contact.frozen is not None  # the step just linearized
        return self.contact.frozen["start"]

    def _note_contact_set(self) -> None:
        """Record whether this step's contact set (active / slipping patches) differs
        from the last step's (``set_changed``, ``n_set_changes``)."""
        fr = self.contact.frozen
        assert fr is not None  # called after a step
        # fresh arrays each step; a patch slips only while active, so the two arrays
        # are the pattern (off / stick / slip) of every patch
        now = (fr["active"], fr["slipping"])
        last = self._last_set
        self.set_changed = last is None or not (np.array_equal(now[0], last[0]) and np.array_equal(now[1], last[1]))
        if self.set_changed:
            self.n_set_changes += 1
        self._last_set = now

    # ---------------------------------------------------------- state access
    def coordinates(self, mbs=None):
        """(q, q_t) of the sole: [p, e, η] (absolute) and their rates."""
        import exudyn as exu

        mbs = mbs or self.mbs
        C, Ct = exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t
        qr = mbs.GetNodeOutput(self.node_rigid, C)
        vr = mbs.GetNodeOutput(self.node_rigid, Ct)
        qm = mbs.GetNodeOutput(self.node_modal, C)
        vm = mbs.GetNodeOutput(self.node_modal, Ct)
        return self.q_ref + np.concatenate([qr, qm]), np.concatenate([vr, vm])

    def accelerations(self, mbs=None) -> np.ndarray:
        """q̈ of the sole's coordinates [p̈, ë, η̈] at the current state."""
        import exudyn as exu

        mbs = mbs or self.mbs
        A = exu.OutputVariableType.Coordinates_tt
        return np.concatenate([mbs.GetNodeOutput(self.node_rigid, A), mbs.GetNodeOutput(self.node_modal, A)])

    def contact_state(self, mbs=None) -> ContactState:
        """The patch forces acting now (those of the current step's linear law, i.e.
        what the sole receives)."""
        q, q_t = self.coordinates(mbs)
        if self.contact.frozen is not None:
            return self.contact.evaluate_frozen(q, q_t)
        return self.contact.evaluate(q, q_t)[0]

    def contact_wrench(self, mbs=None, point=None) -> np.ndarray:
        """Total ground wrench on the sole [F, τ] (world axes, N, N·m), moment at
        ``point`` (default: the sole-frame origin)."""
        q, _ = self.coordinates(mbs)
        st = self.contact_state(mbs)
        c = q[:3] if point is None else np.asarray(point, float)
        F = st.force.sum(axis=0)
        tau = cross_rows(st.x - c, st.force).sum(axis=0)
        return np.concatenate([F, tau])

    def ground_contact(self, point, mbs=None) -> tuple:
        """The ground's action now: wrench [F, τ] (6,) with the moment at ``point``
        (world axes, N, N·m), the centre of pressure (3,) (NaN when no patch pushes)
        and the active patches (np,) bool."""
        from cosim.ffrf_sole.kernels import resultant

        st = self.contact_state(mbs)
        w, cop = resultant(st.x, st.force, st.fn, st.active, np.asarray(point, float))
        return w, cop, st.active

    def deformed_nodes(self, mbs=None) -> np.ndarray:
        """(n, 3) current world positions of all mesh nodes, m."""
        q, _ = self.coordinates(mbs)
        return deformed_nodes(self.modes, q[:3], ep_rotation(q[3:7]), q[7:])[0]

    def bottom_penetration(self, mbs=None) -> np.ndarray:
        """(nb,) penetration of every bottom node into the terrain, m (> 0 = inside)."""
        x = self.deformed_nodes(mbs)[self.modes.bottom]
        h, n = self.contact.height_normal(x)
        return (h - x[:, 2]) * n[:, 2]

    def write_vtk(self, path, mbs=None) -> str:
        """Write the deformed sole (hexahedra, displacement point data) to ``path``
        (.vtu / .vtk via meshio), atomically."""
        from cosim.ffrf_sole.output import write_deformed_mesh

        q, _ = self.coordinates(mbs)
        return write_deformed_mesh(os.fspath(path), self.modes, q)
