"""The result of a static contact solve of ``sole_fem.contact.SoleContact``, and the
error of a solve that failed."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import SolverError

__all__ = ["ContactResult", "ContactSolveError"]


class ContactSolveError(SolverError):
    """The nonlinear contact solve failed (a numerical failure for a valid input); the
    message says what failed and what to try. A ``SolverError`` (exit status 3, reported
    as "solver failed"), and still a ``RuntimeError``."""


@dataclass
class ContactResult:
    """One static contact solve.

    Attributes:
        delta: (6,) plate pose [p, θ] (m, rad).
        wrench: (6,) wrench on the foot, at the foot's sole-frame origin, foot axes (N, N·m).
        wrench_world: (6,) same wrench in rest-frame axes (moment still at p).
        mu: (6,) [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] of ``wrench`` (NaN CoP if F_z ≤ 0).
        u: (3n,) nodal displacements, m.
        bottom: (nb,) bottom node ids; ``bottom_xy`` their rest x, y (m).
        active: (nb,) bool, nodes in contact.
        reaction: (nb, 3) ground reaction force on each bottom node, N (rest axes).
        pressure: (nb,) normal reaction / tributary area, Pa (0 off contact).
        contact_points: (nb, 3) current positions of the bottom nodes, m.
        iterations: Newton / active-set iterations; converged: bool.
    """

    delta: np.ndarray
    wrench: np.ndarray
    wrench_world: np.ndarray
    mu: np.ndarray
    u: np.ndarray
    bottom: np.ndarray
    bottom_xy: np.ndarray
    active: np.ndarray
    reaction: np.ndarray
    pressure: np.ndarray
    contact_points: np.ndarray
    iterations: int
    residual: float
    info: dict = field(default_factory=dict)
    #: (f, K, free, lu): the converged state's internal force and tangent (CSR), and the
    #: free DOFs and factorization of the last Newton step (same contact set, the
    #: previous iterate's tangent), kept so that :func:`plate_tangent` assembles and
    #: factorizes nothing again
    _state: tuple | None = field(default=None, repr=False, compare=False)

    @property
    def contact_fraction(self) -> float:
        """Fraction of bottom nodes in contact."""
        return float(np.mean(self.active))
