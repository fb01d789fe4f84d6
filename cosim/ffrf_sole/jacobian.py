"""The Newton Jacobian with flexible soles: keep the expensive part, swap the
contact's share.

Exudyn's implicit generalized-α solver builds its Newton matrix (scaled by
s = β h², Arnold & Brüls' algorithm) as

    J = β' s M + s (K + γ' D) + [constraint Jacobians],   β' = (1 − α_m) / (β h² (1 − α_f)),
    γ' = γ / (β h),

with K, D the derivatives of the force terms. Each flexible sole's contact enters
it only through its ``ObjectGenericODE2``, whose K_c and D_c = c K_c are known exactly
(the step's linearization, :mod:`cosim.ffrf_sole.contact`): its share is
s (1 + γ' c) K_c on the sole's coordinates. Everything else — the FFRF bodies
(differentiated numerically by Exudyn: 2 (7 + m) evaluations of O(m²) equations,
~34 ms per sole at 93 modes), the robot's kinematic tree, the joints — changes
slowly with the state, while the contact's share jumps whenever a patch lands,
lifts off or starts or stops sliding, and the modified Newton then needs a new
matrix.

:class:`ContactSwapJacobian` is a ``SetUserFunctionComputeNewtonJacobian`` user
function that does Exudyn's computation itself (the same pieces, same factors;
checked against Exudyn's own matrix in the tests), keeps ``J_base = J − contact
share``, and, when Newton asks for a new matrix after a change of the contact set,
returns ``J_base + the new contact share`` without recomputing the rest. A second
request within the same step (the swap was not enough), a request without a
contact change (the rest went stale) or a new step size gets the full computation.
"""

from __future__ import annotations

import numpy as np


class ContactSwapJacobian:
    """Solver user function (see the module docstring) for the flexible soles
    ``soles`` (each with ``contact_object``, ``node_rigid``, ``node_modal`` and the
    step's contact K in ``contact_stiffness``). Counters: ``n_full`` (full
    computations), ``n_swap`` (contact swaps)."""

    def __init__(self, mbs, soles, contact_damping: float, max_age: int | None = None):
        self.soles = list(soles)
        self.max_age = max_age  # steps after which a swap recomputes in full instead
        self.base_index = -1
        self.c = float(contact_damping)
        self.ltg = []
        for s in self.soles:
            i_r = mbs.GetNodeODE2Index(s.node_rigid)
            i_m = mbs.GetNodeODE2Index(s.node_modal)
            self.ltg.append(np.r_[np.arange(i_r, i_r + 7), np.arange(i_m, i_m + s.modes.n_modes)])
        self.base = None  # J − contact share at the last full computation
        self.base_step = None  # step size it was computed for
        self.contact_changed = True  # set by the host when a sole's contact set changed
        self.swapped_in_step = -1  # step index of the last swap
        self.n_full = 0
        self.n_swap = 0

    def factors(self, solver) -> tuple:
        """(s, β' s, γ') of the solver's current step (see the module docstring)."""
        h = solver.it.currentStepSize
        beta, gamma = solver.newmarkBeta, solver.newmarkGamma
        am, af = solver.alphaM, solver.alphaF
        s = beta * h * h
        return s, (1.0 - am) / (h * h * beta * (1.0 - af)) * s, gamma / (h * beta)

    def contact_share(self, solver, n: int) -> np.ndarray:
        """The soles' contact share s (1 + γ' c) K_c of the Newton matrix (n × n)."""
        s, _, gp = self.factors(solver)
        out = np.zeros((n, n))
        w = s * (1.0 + gp * self.c)
        for sole, idx in zip(self.soles, self.ltg):
            out[np.ix_(idx, idx)] += w * sole.contact_stiffness
        return out

    def full(self, solver, mbs, ss) -> np.ndarray:
        """Exudyn's Newton matrix, computed from its pieces (what
        ``ComputeNewtonJacobian`` does without a user function), set in the solver
        and returned."""
        s, bps, gp = self.factors(solver)
        solver.ComputeJacobianODE2RHS(mbs, -s, -gp * s, -s, ss.timeIntegration.computeLoadsJacobian)
        solver.ComputeJacobianAE(mbs, 1.0, gp, 1.0, False)
        J = np.array(solver.GetSystemJacobian())
        M = np.asarray(solver.GetSystemMassMatrix())
        k = M.shape[0]
        J[:k, :k] += bps * M
        solver.SetSystemJacobian(J)
        return J

    def __call__(self, solver, mbs, ss) -> None:
        h = solver.it.currentStepSize
        step = solver.it.currentStepIndex
        fresh = self.max_age is None or step - self.base_index <= self.max_age
        if (
            self.base is not None
            and self.contact_changed
            and h == self.base_step
            and self.swapped_in_step != step
            and fresh
        ):
            J = self.base + self.contact_share(solver, self.base.shape[0])
            solver.SetSystemJacobian(J)
            self.swapped_in_step = step
            self.n_swap += 1
        else:
            J = self.full(solver, mbs, ss)
            self.base = J - self.contact_share(solver, J.shape[0])
            self.base_step = h
            self.base_index = step
            self.n_full += 1
        self.contact_changed = False
        # Exudyn's own computation clears the request flag; a user function must too, or
        # Newton asks for a new matrix at every iteration
        mbs.solverSignalJacobianUpdate = False
