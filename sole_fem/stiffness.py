"""One call from sole parameters to K6, J(μ0) and δ0: what ``softsole stiffness`` prints
and what ``sole_fem.presets`` stores.

The hook for the contact-linearized J(μ0): :data:`JACOBIAN_METHODS` maps a method name
to a function ``f(ctx) -> (J, delta0)`` where ``ctx`` is a :class:`StiffnessContext`
(material, size, F_z0, mesh, the contacting sole, K6). Methods:

- ``"linear_chain_rule"``: J from K6 by the chain rule and δ0 = K6⁻¹ · (−w0) (linear
  elastic, bonded bottom, no lift-off);
- ``"contact_neo_hookean"`` (:data:`DEFAULT_JACOBIAN_METHOD`): the tangent of the
  preloaded neo-Hookean sole in unilateral contact with flat ground
  (``sole_fem.linearize``).

K6 is always the linear, bonded plate stiffness: the Schur complement of the rest
tangent (the neo-Hookean law's tangent at F = I is the linear-elastic stiffness), whose
factorization the default method reuses for the first Newton step of its preloaded
contact solve — one assembly and one factorization for both.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from .checks import floats, positive
from .material import Material
from .model import GRAVITY, SoleModel

if TYPE_CHECKING:
    import skfem

    from .contact import SoleContact

#: Default sole size (L, W, H), m.
DEFAULT_SIZE = (0.224, 0.13, 0.02)
#: Default robot mass, kg (F_z0 = M g / 2).
DEFAULT_MASS = 39.0
#: Default structured hex mesh (nx, ny, nz), chosen by the convergence study
#: (``sole_fem.convergence``).
DEFAULT_MESH = (22, 13, 4)


@dataclass
class StiffnessContext:
    """Everything a J(μ0) method may need (SI units). ``contact``: the neo-Hookean
    :class:`sole_fem.contact.SoleContact` of the sole on flat ground, whose rest
    tangent and factorization also gave K6 (the default method reuses them for the
    first Newton step of the preloaded solve). ``K6``: the bonded plate stiffness."""

    material: Material
    size: tuple[float, float, float]
    fz0: float
    mesh: skfem.MeshHex
    contact: SoleContact
    K6: np.ndarray


@dataclass
class StiffnessResult:
    """Result of :func:`compute_stiffness`.

    Attributes:
        K6: plate stiffness at the top-face centre (order x, y, z, rx, ry, rz; SI).
        J: ∂μ/∂δ at μ0.
        delta0: nominal deformation (m, rad).
        fz0: nominal vertical force, N.
        n_nodes, n_elements: mesh size.
        mesh_divisions: (nx, ny, nz).
        jacobian_method: name of the J(μ0) method used.
        wall_time_s: wall time of the whole computation, s.
        sole_model: the resulting :class:`SoleModel`.
    """

    K6: np.ndarray
    J: np.ndarray
    delta0: np.ndarray
    fz0: float
    n_nodes: int
    n_elements: int
    mesh_divisions: tuple
    jacobian_method: str
    wall_time_s: float
    sole_model: SoleModel
    extra: dict = field(default_factory=dict)

    def to_json_dict(self) -> dict:
        return {
            "reference_point": "centre of the sole's top face (sole frame origin), x forward, z up",
            "K6": self.K6.tolist(),
            "J": self.J.tolist(),
            "delta0": self.delta0.tolist(),
            "fz0": self.fz0,
            "mesh": {"nodes": self.n_nodes, "elements": self.n_elements, "divisions": list(self.mesh_divisions)},
            "jacobian_method": self.jacobian_method,
            "wall_time_s": self.wall_time_s,
        }


def _linear_chain_rule(ctx: StiffnessContext):
    K6 = ctx.K6
    w0 = np.array([0.0, 0.0, ctx.fz0, 0.0, 0.0, 0.0])
    tmp = SoleModel.from_K6(K6, ctx.fz0, *ctx.size)
    return tmp.J, -np.linalg.solve(K6, w0)


def _contact_neo_hookean(ctx: StiffnessContext):
    """J(μ0) of the preloaded neo-Hookean sole in unilateral contact with flat ground
    (``sole_fem.linearize``); δ0 from the same nonlinear solve."""
    from .linearize import linearize

    lin = linearize(ctx.contact, fz0=ctx.fz0)
    return lin.J, lin.delta0


JACOBIAN_METHODS = {"linear_chain_rule": _linear_chain_rule, "contact_neo_hookean": _contact_neo_hookean}
DEFAULT_JACOBIAN_METHOD = "contact_neo_hookean"


def _check_size(size: Iterable[float]) -> tuple[float, float, float]:
    vals = [
        positive(f"size {name}", v, "m") for name, v in zip("LWH", floats("size", size, 3, "three lengths L W H in m"))
    ]
    if vals[2] >= min(vals[0], vals[1]):
        raise ValueError(f"sole thickness H = {vals[2]} m must be smaller than its length and width")
    return vals[0], vals[1], vals[2]


R = TypeVar("R", bound=StiffnessResult)


def compute_stiffness(
    material: Material | None = None,
    size=DEFAULT_SIZE,
    mass: float = DEFAULT_MASS,
    mesh=DEFAULT_MESH,
    jacobian_method: str | None = None,
) -> StiffnessResult:
    """K6, J(μ0), δ0 of a rectangular sole.

    Args:
        material: foam (default: the paper's E = 0.32 MPa, ν = 0.31).
        size: (L, W, H), m.
        mass: robot mass M, kg; F_z0 = M g / 2.
        mesh: (nx, ny, nz) hex divisions.
        jacobian_method: a key of :data:`JACOBIAN_METHODS` (default
            :data:`DEFAULT_JACOBIAN_METHOD`).
    """
    from .mesh import box_mesh

    t0 = time.perf_counter()
    material = material or Material()
    size = _check_size(size)
    mass = positive("mass", mass, "kg")
    try:
        divs = tuple(int(n) for n in mesh)
    except (TypeError, ValueError):
        raise ValueError(f"mesh must be three integers NX NY NZ, got {mesh!r}") from None
    if len(divs) != 3 or any(d < 1 for d in divs) or any(int(a) != a for a in mesh):
        raise ValueError(f"mesh must be three integers NX NY NZ ≥ 1, got {mesh!r}")
    if np.prod(divs) > 200_000:
        raise ValueError(f"mesh {divs} has {np.prod(divs)} elements; at most 200000 are allowed")
    method = check_jacobian_method(jacobian_method)
    fz0 = mass * GRAVITY / 2.0
    m = box_mesh(size[0], size[1], size[2], divs[0], divs[1], divs[2])
    return solve_stiffness(
        StiffnessResult,
        m,
        material,
        size,
        fz0,
        method,
        t0,
        mesh_meta={"divisions": list(divs)},
        meta={"reference_point": "centre of the sole's top face", "generator": "sole_fem.stiffness.compute_stiffness"},
        mesh_divisions=divs,
    )


def check_jacobian_method(jacobian_method: str | None) -> str:
    """The J(μ0) method's name: ``jacobian_method``, or the default when None."""
    method = jacobian_method or DEFAULT_JACOBIAN_METHOD
    if method not in JACOBIAN_METHODS:
        raise ValueError(f"unknown jacobian method {method!r}; known: {sorted(JACOBIAN_METHODS)}")
    return method


def solve_stiffness(
    cls: type[R],
    mesh: skfem.MeshHex,
    material: Material,
    size: tuple[float, float, float],
    fz0: float,
    method: str,
    t0: float,
    mesh_meta: dict,
    meta: dict,
    mesh_divisions: tuple,
    **extra,
) -> R:
    """K6, J(μ0), δ0 of the sole meshed by ``mesh`` (size (L, W, H), m; nominal load
    ``fz0``, N), as a ``cls`` result (:class:`StiffnessResult` or a subclass, whose own
    fields are ``extra``) holding its :class:`SoleModel`; ``mesh_meta`` and ``meta`` go
    into the model's ``meta`` (``mesh`` and top level), ``t0`` is when the call began."""
    from threadpoolctl import threadpool_limits

    from .contact import SoleContact

    # BLAS on one thread: the dense products here are small, and a second thread only
    # adds its start-up (default mesh, 2 cores: median 0.24 -> 0.19 s, results equal to
    # 1e-15; benchmarks/bench_sole_linear.py)
    with threadpool_limits(1):
        # one assembly and one factorization of the rest tangent (= the linear-elastic K,
        # the neo-Hookean law's tangent at F = I) give K6 and the preloaded solve's first
        # Newton step (the linear solution: a warm start for the nonlinear one)
        sc = SoleContact(mesh, material, model="neo_hookean")
        K6 = sc.bonded_plate_stiffness()
        ctx = StiffnessContext(material, size, fz0, mesh, sc, K6)
        J, delta0 = JACOBIAN_METHODS[method](ctx)
    n_nodes, n_elements = int(mesh.p.shape[1]), int(mesh.t.shape[1])
    sole = SoleModel(
        length=size[0],
        width=size[1],
        thickness=size[2],
        fz0=fz0,
        K6=K6,
        J=J,
        delta0=delta0,
        meta={
            "material": material.to_dict(),
            "mesh": {"type": "hex", **mesh_meta, "nodes": n_nodes, "elements": n_elements},
            "jacobian_method": method,
            **meta,
        },
    )
    return cls(
        K6=K6,
        J=J,
        delta0=np.asarray(delta0, float),
        fz0=fz0,
        n_nodes=n_nodes,
        n_elements=n_elements,
        mesh_divisions=mesh_divisions,
        jacobian_method=method,
        wall_time_s=time.perf_counter() - t0,
        sole_model=sole,
        **extra,
    )
