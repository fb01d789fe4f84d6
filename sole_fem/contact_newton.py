"""The Newton / active-set solve of ``sole_fem.contact.SoleContact`` (its module
docstring: the plate DoF eliminated by a Schur complement, the active set updated
after every Newton iteration)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .contact_linalg import factorize
from .contact_result import ContactResult
from .geometry import skew, skew_rows
from .model import mu_of_wrench

if TYPE_CHECKING:
    from .contact import SoleContact

__all__ = ["newton_solve", "initial_state"]


def initial_state(sc: SoleContact, force_mode):
    """Rest state; on uneven ground (wrench driven) a first contact set from a
    displacement-driven vertical push, so that enough nodes touch."""
    n = sc.fe.n_nodes
    u = np.zeros(3 * n)
    q = np.zeros(6)
    Xb = sc.X[sc.bottom]
    hb = sc.ground_height(Xb[:, 0], Xb[:, 1])
    gap = Xb[:, 2] - hb  # >= 0
    active = gap <= 1e-12 + 1e-9 * sc.H
    stick = np.column_stack([Xb[:, 0], Xb[:, 1], hb])
    nb = len(active)
    if force_mode and active.sum() < min(nb, max(8, nb // 10)):
        g = float(np.sort(gap)[min(nb - 1, max(8, nb // 5))])
        pre = newton_solve(sc, np.array([0, 0, -g, 0, 0, 0.0]), False, 4, 1e-6, 60)
        return pre.u.copy(), pre.delta.copy(), pre.active.copy(), stick
    return u, q, active, stick


def newton_solve(sc: SoleContact, target, force_mode, n_steps, tol, max_iter, init=None) -> ContactResult:
    """The static equilibrium of ``sc`` driven to ``target`` (a plate pose, or a
    wrench in foot axes when ``force_mode``) in ``n_steps`` load steps: Newton with
    an active set on the bottom nodes (``sole_fem.contact``'s module docstring)."""
    fe, law = sc.fe, sc.law
    nb = len(sc.bottom)
    u, q, active, stick = initial_state(sc, force_mode and init is None)
    # ground offset of each bottom node's stick point below its rest position (0 on
    # flat ground): gaps are u_z - g0, free of the cancellation of X_z + u_z - h
    g0 = stick[:, 2] - sc.X[sc.bottom][:, 2]
    f_applied = float(np.linalg.norm(target[:3])) if force_mode else 0.0
    if init is not None:
        u, q, active = init.u.copy(), init.delta.copy(), init.active.copy()
    q_start = q.copy()
    it = 0
    res = np.inf
    toggles = np.zeros(nb, dtype=int)
    lu_last = free_last = None
    for step in range(1, n_steps + 1):
        s = step / n_steps
        q_goal = None if force_mode else q_start + s * (target - q_start)
        w_goal = s * target if force_mode else None
        if not force_mode:
            assert q_goal is not None
            q = q_goal.copy()
        changed = True
        k_step = 0
        for _ in range(max_iter):
            # impose plate and contact kinematics
            ut = sc._top_displacements(q)
            xt = sc.X[sc.top] + ut
            u[sc.top_dofs] = ut.ravel()
            act = np.flatnonzero(active)
            if act.size:
                u[sc.bot_dofs[act].ravel()] = (stick[act] - sc.X[sc.bottom[act]]).ravel()
            at_rest = act.size == nb and not u.any() and not q.any()
            if at_rest:  # the rest state: tangent and factorization computed once
                f, K, free, lu = sc._rest()
            else:
                f, K = fe.force_and_tangent(u, law)
                lu = None
            fixed = np.zeros(fe.ndof, bool)
            fixed[sc.top_dofs] = True
            fixed[sc.bot_dofs[act].ravel()] = True
            if not at_rest:
                free = np.flatnonzero(~fixed)
            T = sc._plate_map(q)
            Q_int = -sc.plate_wrench_world(f, q)  # generalized internal force on the plate
            if force_mode:
                w_world = sc.to_world_axes(w_goal, q)
                r_q = Q_int + w_world
            else:
                r_q = np.zeros(6)
            r_f = f[free]
            # residual relative to the reactions (or the applied force), whatever
            # the units and size of the problem
            scale = max(float(np.linalg.norm(f[fixed])), f_applied, 1e-300)
            res = max(float(np.linalg.norm(r_f)), float(np.linalg.norm(r_q))) / scale
            if res < tol and not changed:
                break
            if force_mode and act.size < 3:
                raise ValueError(
                    "the sole lost contact with the ground (fewer than 3 nodes touch): "
                    "F_z too small or the CoP outside the support"
                )
            Kft = K[free][:, sc.top_dofs] @ T  # (nf, 6)
            if lu is None:
                lu = factorize(K[free][:, free])
            lu_last, free_last = lu, free
            if force_mode:
                Ktt = T.T @ (K[sc.top_dofs][:, sc.top_dofs] @ T)
                if sc.model == "neo_hookean":
                    # geometric terms: moment arms of the top-node forces, and the
                    # applied wrench turning with the foot (w_world = R w_foot)
                    ft = f[sc.top_dofs].reshape(-1, 3)
                    r = xt - q[:3]
                    Ktt[3:, 3:] += np.einsum("aij,ajk->ik", skew_rows(ft), skew_rows(r))
                    Ktt[0:3, 3:6] -= skew(w_world[:3])
                    Ktt[3:6, 3:6] -= skew(w_world[3:])
                Z = lu.solve(np.column_stack([r_f, Kft]))
                S = Ktt - Kft.T @ Z[:, 1:]
                dq = np.linalg.solve(S, -r_q + Kft.T @ Z[:, 0])
                du_f = -(Z[:, 0] + Z[:, 1:] @ dq)
            else:
                dq = np.zeros(6)
                du_f = -lu.solve(r_f)
            du = np.zeros(fe.ndof)
            du[free] = du_f
            du[sc.top_dofs] = T @ dq
            # backtrack if an element would invert
            alpha = 1.0
            for _ls in range(8):
                try:
                    if sc.model == "neo_hookean":
                        trial = u + alpha * du
                        if fe.min_detF(trial) <= 0.05:
                            raise FloatingPointError
                    break
                except FloatingPointError:
                    alpha *= 0.5
            else:
                raise FloatingPointError("Newton step inverts elements")
            u = u + alpha * du
            q = q + alpha * dq
            it += 1
            k_step += 1
            # active set update (linearized reactions / gaps after the step)
            f_pred = f + alpha * (K @ du)
            Rz = f_pred[sc.bot_dofs[:, 2]]
            gap = u[sc.bot_dofs[:, 2]] - g0
            rtol = 1e-10 * scale
            gtol = 1e-10 * max(float(np.abs(u).max()), 1e-15 * sc.H)
            release = active & (Rz < -rtol)
            add = (~active) & (gap < -gtol)
            n_changes = int(release.sum() + add.sum())
            if k_step > 12 and n_changes > 1:
                # safeguard against active-set cycling within a load step: only the
                # most violated half of the changes (at least one)
                viol = np.concatenate(
                    [
                        np.where(release, -Rz / scale, -np.inf),
                        np.where(add, -gap / max(float(np.abs(u).max()), 1e-300), -np.inf),
                    ]
                )
                keep = np.argsort(-viol)[: max(1, n_changes // 2)]
                sel = np.zeros(2 * nb, bool)
                sel[keep] = True
                release &= sel[:nb]
                add &= sel[nb:]
            # a node that keeps toggling sits on the contact boundary (zero gap,
            # zero reaction up to the linearization error): keep it in contact
            toggles += release | add
            release &= toggles <= 4
            changed = bool(release.any() or add.any())
            active = (active & ~release) | add
            if active.sum() == 0:
                raise ValueError("the sole lost all contact with the ground")
        else:
            raise RuntimeError(f"no convergence in {max_iter} iterations (residual {res:.3g})")
    # results (f, K: the last Newton pass's, at the converged u and q)
    w_world = sc.plate_wrench_world(f, q)
    wrench = sc.to_foot_axes(w_world, q)
    R = f[sc.bot_dofs] * active[:, None]
    pressure = np.where(active, R[:, 2], 0.0) / sc.area
    try:
        mu = mu_of_wrench(wrench)
    except ValueError:
        mu = np.concatenate([wrench[:3], [np.nan, np.nan, np.nan]])
    return ContactResult(
        delta=q.copy(),
        wrench=wrench,
        wrench_world=w_world,
        mu=mu,
        u=u,
        bottom=sc.bottom,
        bottom_xy=sc.X[sc.bottom][:, :2],
        active=active.copy(),
        reaction=R,
        pressure=pressure,
        contact_points=sc.X[sc.bottom] + u[sc.bot_dofs],
        iterations=it,
        residual=float(res),
        info={
            "n_steps": n_steps,
            "model": sc.model,
            "max_penetration_m": float(max(0.0, -np.min((sc.X[sc.bottom] + u[sc.bot_dofs])[:, 2] - stick[:, 2]))),
            "max_tension_N": float(max(0.0, -np.min(R[:, 2]))),
        },
        _state=(f, K, free_last, lu_last),
    )
