"""cosim.ffrf_sole.contact and .kernels: the patch law, its per-step linearization
(compiled) and the running Gram sum of its modal block (the patch-integrated terrain
law is tested in tests/test_ffrf_patch_terrain.py)."""

import math

import numpy as np
import pytest

from cosim.ffrf_sole import PatchContact
from sole_fem.ground import FlatGround


@pytest.fixture(scope="module")
def cfg(ffrf_cfg):
    return ffrf_cfg


@pytest.fixture(scope="module")
def modes(ffrf_modes):
    return ffrf_modes


def _tangent(q, dq):
    """Keep δe tangent to the unit sphere of Euler parameters (Exudyn holds |e| = 1)."""
    e = q[3:7]
    dq[3:7] -= (e @ dq[3:7]) * e
    return dq


def test_generalized_force_does_the_virtual_work_of_the_patch_forces(modes, cfg, ffrf_state):
    c = PatchContact(modes, cfg, FlatGround())
    q, qt = ffrf_state(modes)
    st, R, G, r = c.evaluate(q, qt)
    assert st.active.sum() > 10
    Q = c.generalized_force(q, qt)
    rng = np.random.default_rng(5)
    for _ in range(3):
        dq = _tangent(q, rng.standard_normal(q.size) * 1e-7)
        x1 = c.kinematics(q + dq, qt)[3]
        x0 = c.kinematics(q - dq, qt)[3]
        work = np.sum(st.force * (x1 - x0) / 2)
        assert math.isclose(Q @ dq, work, rel_tol=1e-5, abs_tol=1e-12)


def test_no_force_off_the_ground_and_unilateral(modes, cfg, ffrf_state):
    c = PatchContact(modes, cfg, FlatGround())
    q, qt = ffrf_state(modes, z=0.03)  # bottom ≥ 3 mm above the ground despite the tilt
    assert np.all(c.generalized_force(q, qt) == 0.0)
    q, qt = ffrf_state(modes, z=0.0199)
    qt[2] = 10.0  # leaving fast: damping must not pull
    st = c.evaluate(q, qt)[0]
    assert np.all(st.fn >= 0.0)


def test_linearized_step_force_equals_the_law_and_its_tangent(modes, cfg, ffrf_state):
    """In stick, the linearized step force is the nonlinear law at the step start,
    and its K, D predict the law's change to first order."""
    c = PatchContact(modes, cfg, FlatGround())
    q, qt = ffrf_state(modes)
    c.update_anchors(q, qt)  # anchors at the current points: every patch sticks
    Q0, K, D = c.linearize(q, qt, 1e-3)
    st = c.evaluate(q, qt)[0]
    assert c.frozen["active"].sum() == st.active.sum() > 10
    assert not c.frozen["slipping"].any()
    np.testing.assert_allclose(Q0, c.generalized_force(q, qt), rtol=1e-12, atol=1e-9)
    rng = np.random.default_rng(11)
    dq = _tangent(q, rng.standard_normal(q.size) * 1e-9)
    dQ = c.generalized_force(q + dq, qt) - c.generalized_force(q - dq, qt)
    assert np.linalg.norm(K @ (2 * dq) + dQ) < 1e-3 * np.linalg.norm(dQ)
    dv = rng.standard_normal(q.size) * 1e-4
    dv[3:7] = 0.0
    dQv = c.generalized_force(q, qt + dv) - c.generalized_force(q, qt - dv)
    assert np.linalg.norm(D @ (2 * dv) + dQv) < 1e-6 * np.linalg.norm(dQv)
    # the frozen law reports the same patch forces at the step start
    fr = c.evaluate_frozen(q, qt)
    np.testing.assert_allclose(fr.force, st.force, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(c.frozen["start"].force, fr.force, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(c.frozen["start"].fn, fr.fn, rtol=1e-12, atol=1e-12)


def test_linearized_step_predicts_landing_and_slides_at_the_cap(modes, cfg, ffrf_state):
    c = PatchContact(modes, cfg, FlatGround())
    # 5 µm above the ground, falling at 10 mm/s: lands within a 1 ms step
    q, qt = ffrf_state(modes, z=0.02 + 5e-6)
    q[3:7], q[7:] = [1.0, 0.0, 0.0, 0.0], 0.0
    qt[2] = -0.01
    c.update_anchors(q, qt)
    c.linearize(q, qt, 1e-3)
    assert c.frozen["active"].all()
    c.anchor = None
    c.linearize(q, qt, 1e-4)  # a shorter step: not in reach
    assert not c.frozen["active"].any()
    # pressed 3 µm in and dragged sideways 1 mm from the anchors: every patch slides
    # with the Coulomb force μ F_n against the drag
    q, qt = ffrf_state(modes, z=0.02 - 3e-6)
    q[3:7], q[7:] = [1.0, 0.0, 0.0, 0.0], 0.0
    c.anchor = None
    c.update_anchors(q, qt)
    c.anchor[:, 0] -= 1e-3
    Q0, K, D = c.linearize(q, qt, 1e-3)
    st = c.evaluate_frozen(q, qt)
    assert st.slipping.all()
    np.testing.assert_allclose(-st.force[:, 0], cfg.friction * st.fn, rtol=1e-9)
    assert Q0[2] == pytest.approx(st.fn.sum(), rel=1e-12)


def test_step_is_the_anchor_update_then_the_linearization(modes, cfg, ffrf_state):
    """PatchContact.step (one compiled pass) = update_anchors + linearize (numpy
    nonlinear law for the anchors, then the kernel), also with sliding patches."""
    rng = np.random.default_rng(21)
    a, b = PatchContact(modes, cfg, FlatGround()), PatchContact(modes, cfg, FlatGround())
    q, qt = ffrf_state(modes)
    qt = rng.standard_normal(q.size) * 1e-2
    a.evaluate(q, qt)
    a.anchor += rng.normal(0.0, 3e-5, a.anchor.shape)  # some patches beyond the cone
    b.anchor = a.anchor.copy()
    a.update_anchors(q, qt)
    Qa, Ka, Da = a.linearize(q, qt, 1e-3)
    Qb, Kb, Db = b.step(q, qt, 1e-3)
    assert 0 < b.frozen["slipping"].sum() < b.frozen["active"].sum()
    np.testing.assert_allclose(b.anchor, a.anchor, rtol=0, atol=1e-15)
    np.testing.assert_allclose(Qb, Qa, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(Kb, Ka, rtol=1e-12, atol=1e-12 * np.abs(Ka).max())
    np.testing.assert_allclose(Db, Da, rtol=1e-12, atol=1e-12 * np.abs(Da).max())


def test_modal_block_running_sum_equals_a_fresh_one(modes, cfg, ffrf_state):
    """The k_t Gram sum kept across steps (patches landing and lifting off, one step
    with none in contact) equals the stiffness of a contact with no history, with
    normal and tangential penalties equal and unequal."""
    rng = np.random.default_rng(4)
    for tp in (cfg.tangential_penalty, 0.6 * cfg.tangential_penalty):
        c2 = type(cfg)(tangential_penalty=tp)
        run = PatchContact(modes, c2, FlatGround())
        counts = []
        for z in (0.0199, 0.01995, 0.025, 0.0199, 0.01993, 0.01998):
            q, qt = ffrf_state(modes, z=z)
            q[3:7] = [1.0, rng.normal(0, 0.01), rng.normal(0, 0.01), 0.0]
            q[3:7] /= np.linalg.norm(q[3:7])
            run.anchor = None
            _, K, _ = run.linearize(q, qt, 1e-3)
            fresh = PatchContact(modes, c2, FlatGround())
            _, K0, _ = fresh.linearize(q, qt, 1e-3)
            assert np.array_equal(run.frozen["active"], fresh.frozen["active"])
            scale = max(np.abs(K0).max(), 1.0)
            assert np.abs(K - K0).max() < 1e-12 * scale, (tp, z)
            counts.append(int(run.frozen["active"].sum()))
        assert min(counts) == 0 and max(counts) > 40 and len(set(counts)) > 3, counts


def test_compiled_kinematics_match_the_formula(modes, cfg, ffrf_state):
    """x = p + R (c + Φ̄ η), v = ṗ + R (ω × r + Φ̄ η̇), ω = G ė (sole frame)."""
    from cosim.ffrf_sole import ep_glocal, ep_rotation

    rng = np.random.default_rng(9)
    c = PatchContact(modes, cfg, FlatGround())
    q, _ = ffrf_state(modes)
    qt = rng.standard_normal(q.size)
    R, G, r, x, v = c.kinematics(q, qt)
    R0, G0 = ep_rotation(q[3:7]), ep_glocal(q[3:7])
    r0 = modes.patch_centre + (modes.patch_modes @ q[7:])
    w = G0 @ qt[3:7]
    v0 = qt[:3] + (np.cross(w, r0) + modes.patch_modes @ qt[7:]) @ R0.T
    np.testing.assert_allclose(R, R0, atol=1e-15)
    np.testing.assert_allclose(G, G0, atol=1e-15)
    np.testing.assert_allclose(r, r0, atol=1e-15)
    np.testing.assert_allclose(x, q[:3] + r0 @ R0.T, atol=1e-15)
    np.testing.assert_allclose(v, v0, rtol=1e-12, atol=1e-12)


def test_frozen_law_is_linear_within_the_step(modes, cfg, ffrf_state):
    """Away from the step start the patches get f0 − K_p Δx − c K_p Δv (the step's
    linear law, compiled), zero on the patches not in contact."""
    rng = np.random.default_rng(17)
    c = PatchContact(modes, cfg, FlatGround())
    q, qt = ffrf_state(modes)
    c.update_anchors(q, qt)
    c.linearize(q, qt, 1e-3)
    fr = c.frozen
    dq = _tangent(q, rng.standard_normal(q.size) * 1e-6)
    dv = rng.standard_normal(q.size) * 1e-3
    st = c.evaluate_frozen(q + dq, qt + dv)
    x1, v1 = c.kinematics(q + dq, qt + dv)[3:]
    dx, dvel = x1 - fr["x"], v1 - fr["v"]
    f = fr["f"] - np.einsum("pij,pj->pi", fr["K"], dx + cfg.contact_damping * dvel)
    f[~fr["active"]] = 0.0
    assert 0 < fr["active"].sum() < modes.n_patches
    np.testing.assert_allclose(st.force, f, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(st.fn, (f * st.normal).sum(axis=1), rtol=1e-12, atol=1e-9)


def test_modal_rank_rows_compiled_equals_numpy(modes):
    """The compiled rows of the modal block's per-step part (kernels.modal_rank_rows)
    against numpy: Σ_p Φ̄_pᵀ (K_l,p − k_t I) Φ̄_p over the patches in contact, the
    patches whose normal correction vanishes (flat, fully in contact, k_n = k_t)
    left out, the sliding ones with their μ k_n d mᵀ."""
    from cosim.ffrf_sole.kernels import modal_rank_rows

    rng = np.random.default_rng(7)
    npch, m = modes.n_patches, modes.n_modes
    P = modes.patch_modes
    P2 = np.ascontiguousarray(P.reshape(-1, m))
    unit = lambda a: a / np.linalg.norm(a, axis=1)[:, None]  # noqa: E731
    nl = unit(np.array([0.0, 0.0, 1.0]) + 0.2 * rng.standard_normal((npch, 3)))
    dl = unit(rng.standard_normal((npch, 3)))
    ml = nl * rng.uniform(0.3, 1.0, (npch, 1)) + 0.05 * rng.standard_normal((npch, 3))
    kn = rng.uniform(1e4, 3e4, npch)
    kt = kn * rng.uniform(0.5, 1.0, npch)
    flat = rng.random(npch) < 0.3
    ml[flat], kt[flat] = nl[flat], kn[flat]  # no normal correction there
    act = rng.random(npch) < 0.7
    slip = act & (rng.random(npch) < 0.4)
    mu = 0.8
    U, W, V, Z = modal_rank_rows(P2, act, slip, nl, dl, ml, kn, kt, mu)
    sel = act & ~flat
    assert len(U) == sel.sum() and len(V) == slip.sum() > 5
    expect = np.zeros((m, m))
    for p in np.flatnonzero(act):
        Kl = np.outer(nl[p], kn[p] * ml[p] - kt[p] * nl[p]) + slip[p] * mu * kn[p] * np.outer(dl[p], ml[p])
        expect += P[p].T @ Kl @ P[p]
    got = U.T @ W + V.T @ Z
    np.testing.assert_allclose(got, expect, rtol=1e-10, atol=1e-10 * np.abs(expect).max())


def test_frame_blocks_compiled_equal_the_products(modes):
    """kernels.frame_blocks against the BLAS products it replaced: K's frame rows and
    columns Br̄ᵀ K_l Br̄, Φ̄ᵀ K_l Br̄ and (Φ̄ᵀ K_lᵀ Br̄)ᵀ, the rows of the patches not
    in contact being zero; the modal block is left as it was."""
    from cosim.ffrf_sole.kernels import frame_blocks

    rng = np.random.default_rng(8)
    npch, m = modes.n_patches, modes.n_modes
    P2 = np.ascontiguousarray(modes.patch_modes.reshape(-1, m))
    act = rng.random(npch) < 0.6
    rows = np.repeat(act, 3)[:, None]
    Br, KBr, KtBr = (rng.standard_normal((3 * npch, 7)) * rows for _ in range(3))
    K = np.full((7 + m, 7 + m), 3.0)
    frame_blocks(P2, act, Br, KBr, KtBr, K)
    np.testing.assert_allclose(K[:7, :7], Br.T @ KBr, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(K[7:, :7], P2.T @ KBr, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(K[:7, 7:], (P2.T @ KtBr).T, rtol=1e-12, atol=1e-12)
    assert np.all(K[7:, 7:] == 3.0)
