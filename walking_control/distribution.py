"""ZMP-force distribution (paper §IV, ``docs/controller.md`` §3).

Splits the commanded whole-body ZMP and the LIPM net force
F = M (ω²(x_c − x_z), ω²(y_c − y_z), g) between the feet, enforcing the support
constraints first. All points are world-frame 2-vectors on the ground plane (m);
foot poses are (x, y, yaw) of the sole centre (m, m, rad); forces N.

Double support (DSP), before any projection (``split_double_support``): with
u the unit vector from P_R to P_L, t = (P_ZMP − P_R)·u / ‖P_R P_L‖ (signed, t = ‖P_R P°‖ /
‖P_R P_L‖ between the feet) and h the signed offset of the ZMP from the feet line,

    F^z_L = t F_z,  F^z_R = (1 − t) F_z,
    P_CoP_L = N + (P_ZMP − P_R) / (2t),  P_CoP_R = N + (P_ZMP − P_L) / (2(1 − t))

so each CoP lies on the perpendicular to the feet line at its foot ((L), (R)) and
both feet carry half of the moment about the feet line (F_R a_R = F_L a_L = F_z h/2),
which minimizes Σ (ankle torque)² subject to Σ F_z,i = F_z and Σ F_z,i (CoP_i − ZMP) = 0.

Support constraints (``project_zmp``):
- SSP: the ZMP goes to the closest point of the stance-foot polygon.
- DSP: between (R) and (L) (0 ≤ t ≤ 1) the ZMP goes to the closest point of the
  reduced convex hull P1_R P2_R P2_L P1_L ([P1_i P2_i] = (i) ∩ foot polygon i);
  beyond (R) or (L) it goes to the closest point of that foot's polygon, which then
  carries all the weight.

One addition to the paper (``ForceDistributor``): the reduced hull is *necessary* for
CoPs inside their segments but not sufficient for the equal-moment split (near one
foot the lightly loaded foot's CoP offset h/(2t) grows without bound). So the
per-foot moments are chosen by the same least-squares criterion *with* the bounds
a_i ∈ [P1_i, P2_i]: m_R = clip(F_z h / 2, feasible interval), m_L = F_z h − m_R. This
equals the paper's split whenever the latter is feasible, and always keeps both CoPs
on their feet with the ZMP equation exact.

Tangential forces are split in the same ratio as the vertical ones. Per-foot targets
μ^c_i = [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] are expressed in each sole frame (forces and
CoP rotated by −yaw, CoP relative to the sole centre; feet assumed level), Γ_z = 0.

The polygons and the projection are in ``walking_control.support_area`` (re-exported here).

Public API
----------
- ``DistributionConfig`` (mass, gravity, com_height, foot size, margin)
- ``split_double_support(zmp, p_R, p_L, total_fz) -> (fz_R, fz_L, cop_R, cop_L)``
- ``foot_polygon``, ``closest_point_in_polygon``, ``line_segment_in_polygon``,
  ``reduced_support_hull``, ``project_zmp``: re-exported from
  ``walking_control.support_area`` (their signatures are in its docstring)
- ``ForceDistributor(config).distribute(zmp_cmd, com, phase, stance, pose_R, pose_L)
  -> DistributionResult``; ``distribute_feet(zmp_cmd, com, phase, stance, foot_R,
  foot_L)`` the same from the feet references (x, y, z, yaw)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sole_fem.checks import floats, number, vec2
from sole_fem.gait import PHASES, SIDES
from walking_control.distribution_kernels import ROW, distribute, distribute_feet, distribute_feet_top, top_face
from walking_control.support_area import (
    closest_point_in_polygon,
    foot_polygon,
    half_sizes,
    line_segment_in_polygon,
    project_zmp,
    reduced_support_hull,
)
from walking_control.support_kernels import GEO, SUPPORT

__all__ = [
    "DistributionConfig",
    "DistributionResult",
    "ForceDistributor",
    "closest_point_in_polygon",
    "foot_polygon",
    "line_segment_in_polygon",
    "project_zmp",
    "reduced_support_hull",
    "split_double_support",
]


@dataclass
class DistributionConfig:
    """Parameters of the ZMP-force distribution.

    mass: robot mass M (kg); gravity: g (m/s²); com_height: z_c (m), ω² = g / z_c.
    foot_length, foot_width: the rectangular sole footprint (m), HRP-4's 0.224 × 0.13.
    margin: the support polygons are shrunk by this distance on every side (m), a
        safety margin for the CoP (0 = the paper's foot shape).
    min_feet_distance: below this distance between the sole centres (m) the DSP split
        is undefined: ``ForceDistributor`` then puts everything on the stance foot, as in
        SSP, and flags the result ``degenerate`` (feet that close mean a bad foot estimate,
        not a reason to stop a walking robot).
    """

    mass: float = 39.0
    gravity: float = 9.81
    com_height: float = 0.78
    foot_length: float = 0.224
    foot_width: float = 0.13
    margin: float = 0.0
    min_feet_distance: float = 0.05

    def __post_init__(self) -> None:
        for name in ("mass", "gravity", "com_height", "foot_length", "foot_width", "min_feet_distance"):
            number(f"DistributionConfig.{name}", getattr(self, name), positive=True)
        half = min(self.foot_length, self.foot_width) / 2
        if not (math.isfinite(self.margin) and 0 <= self.margin < half):
            raise ValueError(f"DistributionConfig.margin must be in [0, {half}) m, got {self.margin!r}")


def split_double_support(zmp, p_R, p_L, total_fz: float):
    """Ankle-torque-minimizing split of (ZMP, F_z) between two feet (``docs/controller.md`` §3).

    zmp, p_R, p_L: world 2-vectors (m), the ZMP and the sole centres; total_fz (N).
    Returns (fz_R, fz_L, cop_R, cop_L) with cop_* world 2-vectors (m). No projection
    is applied: a ZMP beyond (R)/(L) gives a negative force on the far foot. A foot
    with zero force gets its CoP at its sole centre.
    """
    zmp, p_R, p_L = vec2("zmp", zmp), vec2("p_R", p_R), vec2("p_L", p_L)
    total_fz = float(total_fz)
    if not math.isfinite(total_fz) or total_fz < 0:
        raise ValueError(f"total_fz must be a finite force >= 0 N (the ground only pushes), got {total_fz!r}")
    d = p_L - p_R
    dist = float(np.hypot(*d))
    if dist < 1e-6:
        raise ValueError(f"the sole centres coincide (distance {dist:.3g} m): the DSP split needs two distinct feet")
    u = d / dist
    n = np.array([-u[1], u[0]])
    r = zmp - p_R
    t = float(r @ u) / dist
    h = float(r @ n)
    fz_L = total_fz * t
    fz_R = total_fz - fz_L
    cop_L = p_L + (h / (2.0 * t)) * n if abs(t) > 1e-12 else p_L.copy()
    cop_R = p_R + (h / (2.0 * (1.0 - t))) * n if abs(1.0 - t) > 1e-12 else p_R.copy()
    return fz_R, fz_L, cop_R, cop_L


@dataclass
class DistributionResult:
    """Output of ``ForceDistributor.distribute`` (world frame unless said otherwise).

    zmp: the projected ZMP P^s_ZMP (2,) m; projected: whether it moved (> 1e-12 m);
    support: "both", "right" or "left"; fz: (F_z,R, F_z,L) N;
    cop_R, cop_L: (2,) m (a foot without load gets its sole centre);
    force_R, force_L: (3,) N, world frame;
    mu_R, mu_L: (6,) [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] in each sole frame (N, m, N·m);
    mu_top: (2, 6) μ_R, μ_L with their CoPs on the foam's top face (``distribute_feet``
    given its thickness h_top, ``distribution_kernels.top_face``), else None;
    loaded_R, loaded_L: whether the foot is meant to carry load (F_z > 0);
    degenerate: the feet were closer than ``min_feet_distance`` in DSP (handled as SSP).
    row: the kernel's row (``distribution_kernels.SLOTS``); the arrays are views of it,
    projected, force_R, force_L, loaded_R, loaded_L and degenerate read from it when read.
    """

    zmp: np.ndarray
    support: str
    fz: np.ndarray
    cop_R: np.ndarray
    cop_L: np.ndarray
    mu_R: np.ndarray
    mu_L: np.ndarray
    row: np.ndarray
    mu_top: np.ndarray | None = None

    @property
    def projected(self) -> bool:
        return bool(self.row[26])

    @property
    def force_R(self) -> np.ndarray:
        return self.row[8:11]

    @property
    def force_L(self) -> np.ndarray:
        return self.row[11:14]

    @property
    def loaded_R(self) -> bool:
        return bool(self.row[2] > 0.0)

    @property
    def loaded_L(self) -> bool:
        return bool(self.row[3] > 0.0)

    @property
    def degenerate(self) -> bool:
        return bool(self.row[27])


_F8 = np.dtype(np.float64)
_SHAPES = ((2,), (2,), (3,), (3,))  # zmp_cmd, com, pose_R, pose_L
_FOOT = (4,)  # a foot reference (x, y, z, yaw)
_XY_YAW = [0, 1, 3]


def _pose_of(foot, name: str):
    """(x, y, yaw) of a foot reference (x, y, z, yaw): ``ValueError`` naming it if it is
    not 4 numbers."""
    try:
        f = np.asarray(foot, dtype=float)
    except (TypeError, ValueError):
        f = None
    if f is None or f.shape != _FOOT:
        raise ValueError(f"{name} must be a foot reference (x, y, z, yaw) in m, m, m, rad, got {foot!r}")
    return f[_XY_YAW]


def _listed(v):
    """An array as a list of Python floats (``checks.floats`` then reads it fastest)."""
    return v.tolist() if type(v) is np.ndarray else v


class ForceDistributor:
    """Projection + ankle-torque-minimizing split + per-foot targets (module docstring)."""

    def __init__(self, config: DistributionConfig | None = None):
        self.config = config or DistributionConfig()
        c = self.config
        self.omega2 = c.gravity / c.com_height
        self._a, self._b = half_sizes(c.foot_length, c.foot_width, c.margin)
        self._geo = np.empty(len(GEO))  # the kernel's workspace for the DSP geometry
        # ``distribution_kernels.distribute_feet_top``'s constants; the last, h_top, set by the call
        self._consts = np.array([self._a, self._b, c.min_feet_distance, c.mass, self.omega2, c.gravity, math.nan])

    def net_force(self, com, zmp) -> np.ndarray:
        """F = M (ω²(c − z), g) (3,) N, the LIPM ground reaction for COM c and ZMP z (m)."""
        c = self.config
        return c.mass * np.array([*(self.omega2 * (vec2("com", com) - vec2("zmp", zmp))), c.gravity])

    @staticmethod
    def _checked(zmp_cmd, com, pose_R, pose_L) -> tuple:
        """The four inputs validated (``ValueError`` naming the bad one) as float arrays."""
        return (
            np.array(floats("zmp_cmd", _listed(zmp_cmd), 2, "a 2-vector (x, y) in m")),
            np.array(floats("com", _listed(com), 2, "a 2-vector (x, y) in m")),
            np.array(floats("pose_R", _listed(pose_R), 3, "a foot pose (x, y, yaw) in m, m, rad")),
            np.array(floats("pose_L", _listed(pose_L), 3, "a foot pose (x, y, yaw) in m, m, rad")),
        )

    def distribute(self, zmp_cmd, com, phase: str, stance, pose_R, pose_L) -> DistributionResult:
        """zmp_cmd, com: world 2-vectors (m); phase "dsp"/"ssp"; stance "right"/"left"
        (used in SSP); pose_R, pose_L: (x, y, yaw) of the sole centres (m, m, rad).
        One compiled kernel (``walking_control.distribution_kernels.distribute``)."""
        return self._run(zmp_cmd, com, phase, stance, pose_R, pose_L, False)

    def distribute_feet(
        self, zmp_cmd, com, phase: str, stance, foot_R, foot_L, h_top: float | None = None
    ) -> DistributionResult:
        """``distribute`` with the feet given by their references foot_R, foot_L (x, y,
        z, yaw) (m, m, m, rad; the pose is (x, y, yaw)), in one kernel call
        (``distribution_kernels.distribute_feet``). h_top: the foam's thickness (m): the
        result's ``mu_top`` is then μ_R, μ_L moved to its top face (the same call,
        ``distribution_kernels.distribute_feet_top``)."""
        return self._run(zmp_cmd, com, phase, stance, foot_R, foot_L, True, h_top)

    def _run(
        self, zmp_cmd, com, phase: str, stance, pose_R, pose_L, feet: bool, h_top: float | None = None
    ) -> DistributionResult:
        c = self.config
        if phase not in PHASES:
            raise ValueError(f"phase must be one of {PHASES}, got {phase!r}")
        vs = (zmp_cmd, com, pose_R, pose_L)
        shape = _FOOT if feet else _SHAPES[2]
        nd = np.ndarray  # float arrays of the right shapes as they are (written out: quicker than a loop)
        if not (
            type(zmp_cmd) is nd
            and type(com) is nd
            and type(pose_R) is nd
            and type(pose_L) is nd
            and zmp_cmd.dtype == _F8
            and com.dtype == _F8
            and pose_R.dtype == _F8
            and pose_L.dtype == _F8
            and zmp_cmd.shape == _SHAPES[0]
            and com.shape == _SHAPES[1]
            and pose_R.shape == shape
            and pose_L.shape == shape
        ):
            if feet:  # the poses of the references, then validated as such
                vs = (zmp_cmd, com, _pose_of(pose_R, "foot_R"), _pose_of(pose_L, "foot_L"))
                feet = False
            vs = self._checked(*vs)  # validated and converted; else the kernel tests finiteness
        out = np.empty(ROW)
        side = 0 if stance == "right" else 1 if stance == "left" else -1  # SIDES
        top = None
        if h_top is not None:
            top = np.empty((2, 6))
            if self._consts[6] != h_top:
                self._consts[6] = float(h_top)
        if feet and top is not None:
            support = distribute_feet_top(
                vs[0], vs[1], phase == "ssp", side, vs[2], vs[3], self._consts, self._geo, out, top
            )
        else:
            support = (distribute_feet if feet else distribute)(
                vs[0], vs[1], phase == "ssp", side, vs[2], vs[3], self._a, self._b, c.min_feet_distance, c.mass,
                self.omega2, c.gravity, self._geo, out,
            )  # fmt: skip
            if top is not None and support >= 0:
                top_face(out[14:20], out[20:26], self._consts[6], top)
        if support == -3:  # not finite: the detailed error
            if feet:
                vs = (vs[0], vs[1], vs[2][_XY_YAW], vs[3][_XY_YAW])
            self._checked(*vs)
        if support < 0:
            raise ValueError(f"in SSP the stance foot must be one of {SIDES}, got {stance!r}")
        # positional, in the fields' order (quicker than by keyword)
        return DistributionResult(
            out[0:2],  # zmp
            SUPPORT[support],
            out[2:4],  # fz
            out[4:6],  # cop_R
            out[6:8],  # cop_L
            out[14:20],  # mu_R
            out[20:26],  # mu_L
            out,
            top,
        )
