"""The whole-body QP's settings and its variables (``walking_control.wbc``).

``WbcConfig``: weights, per-tick gains, limits and task frames, checked on creation.
``qp_variables(model, config)``: which velocity coordinates of a free-flyer Pinocchio
model are QP variables (the free flyer and every joint not held by
``held_joint_prefixes``), the joints they belong to, the held joints to lock, and the
position and velocity limits of the variable joints — refused with a clear error when
the model has no free-flyer root or a limit is missing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sole_fem.checks import time_step

__all__ = ["QpVariables", "WbcConfig", "qp_variables"]


@dataclass
class WbcConfig:
    """Weights, per-tick gains and limits of the whole-body QP (dimensionless unless stated).

    dt: tick, s. The weights multiply squared errors in m² (CoM, feet positions) or
    rad² (orientations, posture).
    held_joint_prefixes: joints whose name starts with one of these are not QP variables:
    they hold their commanded angle (half-sitting) — by default the arms, hands and neck,
    which no task needs (the legs, the two chest joints and the free flyer remain:
    20 variables instead of 40, which roughly halves the QP's cost). ``()`` = every joint.
    """

    dt: float = 0.005
    w_com: float = 100.0
    w_foot: float = 1000.0
    w_pelvis: float = 10.0
    w_torso: float = 10.0
    w_posture: float = 1e-3
    w_damping: float = 1e-6
    k_com: float = 1.0
    k_foot: float = 1.0
    k_orientation: float = 1.0
    k_posture: float = 0.05
    velocity_scale: float = 1.0
    position_margin: float = 0.005
    eps_abs: float = 1e-9
    max_iter: int = 200
    pelvis_frame: str = "pelvis"
    torso_frame: str = "torso"
    right_foot_frame: str = "r_sole"
    left_foot_frame: str = "l_sole"
    held_joint_prefixes: tuple = (
        "R_SHOULDER",
        "R_ELBOW",
        "R_WRIST",
        "R_HAND",
        "L_SHOULDER",
        "L_ELBOW",
        "L_WRIST",
        "L_HAND",
        "NECK",
    )

    def __post_init__(self) -> None:
        """Raise ``ValueError`` on a non-physical setting."""
        time_step(self.dt, "wbc.dt")
        for name in ("w_com", "w_foot", "w_pelvis", "w_torso", "w_posture", "w_damping"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"wbc.{name} must be a finite weight >= 0, got {v!r}")
        if not self.w_damping > 0 and not self.w_posture > 0:
            raise ValueError(
                "wbc: at least one of w_posture, w_damping must be > 0 (the QP Hessian must be positive definite)"
            )
        for name in ("k_com", "k_foot", "k_orientation", "k_posture"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 <= v <= 1):
                raise ValueError(f"wbc.{name} is a per-tick gain in [0, 1], got {v!r}")
        if not (0 < self.velocity_scale <= 1):
            raise ValueError(f"wbc.velocity_scale must be in (0, 1], got {self.velocity_scale!r}")
        if not (0 <= self.position_margin < 0.2):
            raise ValueError(f"wbc.position_margin must be in [0, 0.2) rad, got {self.position_margin!r}")
        if not all(isinstance(x, str) and x for x in self.held_joint_prefixes):
            raise ValueError("wbc.held_joint_prefixes must be a list of non-empty joint-name prefixes")
        if not (self.eps_abs > 0 and self.max_iter >= 1):
            raise ValueError("wbc.eps_abs must be > 0 and wbc.max_iter >= 1")


@dataclass(frozen=True)
class QpVariables:
    """indices: (n,) velocity indices of the variables (free flyer 0..5 first);
    active_joints: names of the variable joints; locked: Pinocchio joint ids held;
    q_lo, q_hi (rad), v_max (rad/s): limits of the variable joints, in variable order."""

    indices: np.ndarray
    active_joints: list
    locked: list
    q_lo: np.ndarray
    q_hi: np.ndarray
    v_max: np.ndarray


def qp_variables(model, config: WbcConfig) -> QpVariables:
    """The QP's variables and limits on ``model`` (a ``pinocchio.Model``, free-flyer root)."""
    if model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ValueError("WholeBodyQP needs a free-flyer root joint (pinocchio.JointModelFreeFlyer)")
    # joint limits (joints only: indices 7.. in q, 6.. in v)
    q_lo = np.asarray(model.lowerPositionLimit[7:], dtype=float).copy()
    q_hi = np.asarray(model.upperPositionLimit[7:], dtype=float).copy()
    v_max = np.asarray(model.velocityLimit[6:], dtype=float).copy()
    if not (np.isfinite(q_lo).all() and np.isfinite(q_hi).all() and np.isfinite(v_max).all() and (v_max > 0).all()):
        raise ValueError(
            "the model must give finite joint position limits and positive finite velocity limits for every actuated joint"
        )
    held = tuple(config.held_joint_prefixes)
    act = list(range(6))
    active_joints, locked = [], []
    for jid in range(2, model.njoints):
        name = model.names[jid]
        if held and name.startswith(held):
            locked.append(jid)
            continue
        iv = model.joints[jid].idx_v
        act += list(range(iv, iv + model.joints[jid].nv))
        active_joints.append(name)
    indices = np.array(act)
    actj = indices[6:] - 6
    return QpVariables(indices, active_joints, locked, q_lo[actj], q_hi[actj], v_max[actj])
