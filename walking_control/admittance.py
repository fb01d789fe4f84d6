"""Reaction-force (admittance) control of each foot (paper §V, ``docs/controller.md`` §4).

Per foot in contact, the sole-frame pose offset δ = [p_x, p_y, p_z, θ_x, θ_y, θ_z]
(m, rad) of the foot from its reference pose is driven by

    δ̇ = −λ_a J(F_z)⁻¹ (μ^c − μ),      J(F_z) = J(μ0) · blockdiag(I₃, k_f(F_z) I₃)

with μ = [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] (N, N, N, m, m, N·m) the measured wrench
the sole exerts on the foot, μ^c its target from the distribution layer and J, k_f from
the ``SoleModel`` (k_f = F_z/F_z0 saturated to [0.5, 1.5] in DSP, 0.9 in SSP; F_z is the
measured normal force). On the sole plant μ̇ = J δ̇ the error Δμ = μ^c − μ obeys
Δμ̇ = −J δ̇ = λ_a Δμ: it decays as e^{λ_a t} (λ_a = −200 s⁻¹ in the paper).

Two choices of J (``AdmittanceConfig.jacobian``):

- ``"nominal"`` (default, the paper): J(F_z) = J(μ0) · blockdiag(I₃, k_f I₃) as above.
- ``"state"``: J at the *measured* wrench by the chain rule from the sole's K6,
  J(w) = ∂μ/∂w(w) · (−K6 · blockdiag(I₃, k_τ I₃)), k_τ = k_f(F_z) F_z / F_z0, i.e. the same
  F_z law expressed on the torque stiffness (∂CoP/∂θ ≈ k_τ k_θ / F_z = k_f k_θ / F_z0 as in
  the paper), plus the coupling terms J(μ0) drops away from the nominal state (e.g.
  ∂x_CoP/∂p_z = −x_CoP/F_z · ∂F_z/∂p_z when the CoP is off-centre). On a linear sole
  (w = w0 − K6 δ) with a law whose k_τ = 1 (k_f = F_z0/F_z — what the nonlinear FEM's
  fitted law is close to) it is the exact Jacobian at every load.

Why it matters, measured in ``tests/test_admittance.py``: on a linear sole the true
∂CoP/∂θ is k_θ/F_z, so with the paper's law the CoP loop's per-tick factor is 1 + λ_a dt · r with
r = (F_z0/F_z)² (r = 2 F_z0/F_z below the 0.5 saturation) — at λ_a dt = −1 it diverges
for a foot carrying less than F_z0/√2 (135 N for 39 kg), which every foot does during
each DSP transfer. The "state" Jacobian with a law close to the sole's keeps it stable.

Discretization: explicit Euler at the control rate, δ_{k+1} = δ_k + dt δ̇_k. On the
linear plant the error then shrinks by (1 + λ_a dt) per tick — with the paper's
λ_a dt = −1 at 200 Hz that is a dead-beat loop.

Clamps (``AdmittanceConfig``, both always applied): each component of δ̇ is clipped to
``rate_limit`` and each component of δ to ``offset_limit``. When the foot is not in
contact (swing) the whole offset leaks back to zero, δ̇ = −δ / ``leak_time_constant``
(also rate-clipped). When the measured or the target normal force is below ``fz_min``
the CoP rows are not tracked (the measured CoP is meaningless as F_z → 0) and the
roll/pitch offsets leak instead; the force and yaw-moment rows are still tracked.

Measured μ from a wrench [f, τ] at the sole centre (top face of the foam, sole frame):
x_CoP = −τ_y/F_z, y_CoP = τ_x/F_z, Γ_z = τ_z − x_CoP F_y + y_CoP F_x, with the CoP set to
the sole centre when F_z < ``fz_min`` (``mu_from_wrench``).

Output: per foot the 6-vector offset in its sole frame, to add to the foot's
reference pose (position offset rotated by the foot's orientation into the world).

Public API
----------
- ``AdmittanceConfig``
- ``mu_from_wrench(wrench, fz_min) -> (mu (6,), cop_valid)``, ``wrench_from_mu(mu)``
- ``FootAdmittance(sole, config)``: ``update(mu_target, wrench, in_contact, phase, dt)
  -> offset (6,)``, ``hold()``, ``offset``, ``rate``, ``reset()``
- ``AdmittanceController(sole, config)``: ``update(mu_c_R, mu_c_L, wrench_R, wrench_L,
  contact_R, contact_L, phase, dt) -> (offset_R, offset_L)``; phase is the k_f law's
  ("dsp", "ssp" or "fitted"); ``tick(mu_c, wrenches, modes, phase, dt)``: both feet
  (support, swing or hold each) in one kernel call (``admittance_kernels.feet_tick``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sole_fem.checks import floats6, time_step
from sole_fem.model import dmu_dwrench
from walking_control.admittance_kernels import (
    HOLD,
    LEAK,
    LINEAR_LAW,
    PARAMS_SIZE,
    ROW_SIZE,
    SUPPORT,
    admittance_step,
    feet_tick,
    foot_kf,
    foot_tick,
    kf_spec,
    sole_mu,
    tracking_error,
)

JACOBIANS = ("nominal", "state")
_F8 = np.dtype(np.float64)


@dataclass
class AdmittanceConfig:
    """Admittance gains and clamps.

    lambda_a: error pole λ_a (1/s), < 0. Default −50 s⁻¹ (λ_a dt = −0.25): the largest
        pole that keeps the CoP loop stable with a gain margin of 3 over the measured loop
        lags (``admittance_margins.cop_loop_radius``, docs/stabilizer.md §4); the paper's −200 s⁻¹ is dead-beat
        on the model and unstable on the co-simulated robot's lags.
    rate_limit: |δ̇| bound per component (m/s ×3, rad/s ×3).
    offset_limit: |δ| bound per component (m ×3, rad ×3).
    leak_time_constant: time constant (s) with which the offsets return to zero when
        the foot is not in contact (and the roll/pitch ones when the CoP is not tracked).
    fz_min: normal force (N) below which the CoP is not measured/tracked.
    jacobian: "nominal" (the paper's J(μ0)·blockdiag(I₃, k_f I₃)) or "state" (the chain
        rule at the measured wrench, see the module docstring).
    """

    lambda_a: float = -50.0
    rate_limit: tuple = (0.05, 0.05, 0.05, 0.5, 0.5, 0.5)
    offset_limit: tuple = (0.02, 0.02, 0.02, 0.2, 0.2, 0.2)
    leak_time_constant: float = 0.2
    fz_min: float = 10.0
    jacobian: str = "nominal"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lambda_a) and self.lambda_a < 0):
            raise ValueError(f"lambda_a must be a negative number (1/s), got {self.lambda_a!r}")
        for name in ("rate_limit", "offset_limit"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (6,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ValueError(
                    f"{name} must be 6 positive numbers (3 translations, 3 rotations), got {getattr(self, name)!r}"
                )
        if self.jacobian not in JACOBIANS:
            raise ValueError(f"jacobian must be one of {JACOBIANS}, got {self.jacobian!r}")
        for name in ("leak_time_constant", "fz_min"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")


def mu_from_wrench(wrench, fz_min: float = 10.0) -> tuple[np.ndarray, bool]:
    """μ from the wrench [f (N), τ (N·m)] at the sole centre, sole frame.

    Returns (μ (6,), cop_valid); when F_z < fz_min (N) the CoP is reported at the sole
    centre (0, 0), Γ_z = τ_z, and cop_valid is False.
    """
    mu = np.empty(6)
    valid = sole_mu(np.array(floats6("wrench", wrench)), float(fz_min), mu)
    return mu, bool(valid)


def wrench_from_mu(mu) -> np.ndarray:
    """Inverse of ``mu_from_wrench`` (for F_z ≥ fz_min): [f, τ] at the sole centre."""
    fx, fy, fz, x, y, gz = floats6("mu", mu)
    return np.array([fx, fy, fz, y * fz, -x * fz, gz + x * fy - y * fx])


class FootAdmittance:
    """Admittance of one foot; ``sole`` is a ``sole_fem.model.SoleModel`` (uses ``J``
    and its k_f laws, ``kf_law``, read once here).

    The foot's state and last outputs are one row (``admittance_kernels.ROW``), a new
    array at every update: ``offset``, ``mu``, ``error`` and ``cop_tracked`` read it,
    ``rate`` is a view of it and ``clamped`` its clamp mask as an int (both set with it)."""

    def __init__(self, sole, config: AdmittanceConfig | None = None):
        self.config = config or AdmittanceConfig()
        self.sole = sole
        J = np.asarray(sole.J, dtype=float)
        if J.shape != (6, 6) or not np.all(np.isfinite(J)):
            raise ValueError("sole.J must be a finite 6x6 matrix")
        try:
            J_inv = np.linalg.inv(J)
        except np.linalg.LinAlgError:
            raise ValueError("sole.J is singular: the admittance needs an invertible J(μ0)") from None
        if self.config.jacobian == "state":
            K6 = getattr(sole, "K6", None)
            if K6 is None or np.shape(K6) != (6, 6):
                raise ValueError("jacobian = 'state' needs the sole's 6x6 stiffness K6")
            self._K6 = np.asarray(K6, dtype=float)
            self._fz0 = float(sole.fz0)
        cfg = self.config
        # the k_f law of each phase as ``admittance_kernels.foot_kf`` takes it (``kf_spec``)
        fz0 = float(getattr(sole, "fz0", 1.0))
        self._laws: dict[str, np.ndarray] = {}
        for phase in ("dsp", "ssp", "fitted"):
            if phase == "fitted" and not getattr(sole, "has_fitted_law", False):
                self._laws[phase] = kf_spec(LINEAR_LAW, [fz0], [0.0], [0.0])
            else:
                self._laws[phase] = kf_spec(*sole.kf_law(phase))
        # the fixed parameters of ``admittance_kernels.foot_tick`` (``PARAMS``)
        self._params = np.empty(PARAMS_SIZE)
        self._params[:] = (*J_inv.ravel(), *cfg.rate_limit, *cfg.offset_limit, -cfg.lambda_a, cfg.leak_time_constant,
                           cfg.fz_min)  # fmt: skip
        self._J_inv = self._params[0:36].reshape(6, 6)
        self._rl, self._ol = self._params[36:42], self._params[42:48]
        self._no_rate = np.zeros(6)
        self._state_jacobian = cfg.jacobian == "state"
        self.reset()

    def reset(self) -> None:
        self._set(np.zeros(ROW_SIZE), 0)

    def _set(self, row: np.ndarray, clamped: int) -> None:
        """The new row (``admittance_kernels.ROW``) and its clamp mask."""
        self._row = row
        #: δ̇ (6,) of the last update, after the clamps (m/s, rad/s)
        self.rate = row[6:12]
        #: bit i (0-5): component i of δ̇ was clipped to ``rate_limit`` at the last update;
        #: bit 6 + i: component i of δ was clipped to ``offset_limit``
        self.clamped = clamped

    @property
    def _off(self) -> np.ndarray:
        return self._row[0:6]

    @property
    def mu(self) -> np.ndarray:
        """The measured μ (6,) of the last update in contact."""
        return self._row[12:18]

    @property
    def error(self) -> np.ndarray:
        """The tracked error μ^c − μ (6,) of the last update (zeros off contact)."""
        return self._row[18:24]

    @property
    def cop_tracked(self) -> bool:
        """Whether the last update tracked the CoP rows."""
        return bool(self._row[30])

    def J_inv(self, fz: float, phase: str) -> np.ndarray:
        """J(F_z)⁻¹ = blockdiag(I₃, I₃/k_f) J(μ0)⁻¹."""
        k = float(self.sole.kf(fz, phase))
        return np.diag([1.0, 1.0, 1.0, 1.0 / k, 1.0 / k, 1.0 / k]) @ self._J_inv

    def J_state(self, wrench, kf: float) -> np.ndarray:
        """Chain-rule J at the measured wrench (F_z raised to ``fz_min`` if lower):
        ∂μ/∂w(w) · (−K6 · blockdiag(I₃, k_τ I₃)), k_τ = k_f F_z / F_z0."""
        w = np.array(wrench, dtype=float)
        w[2] = max(w[2], self.config.fz_min)
        k_tau = kf * w[2] / self._fz0
        return dmu_dwrench(w) @ (-(self._K6 * np.array([1.0, 1.0, 1.0, k_tau, k_tau, k_tau])))

    def update(self, mu_target, wrench, in_contact: bool, phase: str, dt: float) -> np.ndarray:
        """One control tick; returns the new offset δ (6,) in the sole frame (m, rad).

        mu_target: μ^c (6,); wrench: measured [f, τ] at the sole centre, sole frame;
        in_contact: whether the foot is a support foot now (False: swing, leak);
        phase: the k_f law ("dsp", "ssp", "fitted"); dt: tick (s).
        """
        if not (type(dt) is float and 0.0 < dt < math.inf):  # else checked (and raised) in full
            dt = time_step(dt)
        if not in_contact or not self._state_jacobian:
            out = self._tick(LEAK if not in_contact else SUPPORT, mu_target, wrench, phase, dt)
            if out is not None:
                return out
        cfg = self.config
        g = -cfg.lambda_a
        mu, err = np.empty(6), np.empty(6)
        try:
            t_a, w_a = np.asarray(mu_target, dtype=float), np.asarray(wrench, dtype=float)
            code = tracking_error(t_a, w_a, cfg.fz_min, mu, err) if t_a.shape == w_a.shape == (6,) else -1
        except (TypeError, ValueError):
            code = -1
        if code < 0:  # raise the detailed error
            floats6("mu_target", mu_target)
            floats6("wrench", wrench)
            raise ValueError("mu_target and wrench must be finite 6-vectors")  # pragma: no cover
        track_cop = code >= 2
        k = self._kf(mu[2], phase)  # a sole model from the linear FEM: its own law, ∂CoP/∂θ = k_θ/F_z
        rate_in = g * np.linalg.solve(self.J_state(wrench, k), err) if self._state_jacobian else self._no_rate
        row = np.empty(ROW_SIZE)
        row[12:18], row[18:24], row[30] = mu, err, float(track_cop)
        row[31] = admittance_step(
            self._off,
            err,
            rate_in,
            self._state_jacobian,
            True,
            track_cop,
            g,
            k,
            self._J_inv,
            cfg.leak_time_constant,
            self._rl,
            self._ol,
            dt,
            row[0:6],
            row[6:12],
        )
        row[24:30] = row[0:6]
        self._set(row, int(row[31]))
        return row[24:30]

    def _kf(self, fz: float, phase: str) -> float:
        """k_f of the phase's law at the measured F_z (N; ``admittance_kernels.foot_kf``:
        "fitted" without a fitted law is the linear sole's F_z0 / F_z, F_z raised to
        ``fz_min``)."""
        law = self._laws.get(phase)
        if law is None:
            raise ValueError(f"phase must be one of {tuple(self._laws)}, got {phase!r}")
        return float(foot_kf(float(fz), law, self.config.fz_min))

    def _tick(self, mode: int, mu_target, wrench, phase: str, dt: float):
        """``update`` (or ``hold``) with the nominal Jacobian in one kernel call
        (``admittance_kernels.foot_tick``); None if the inputs are not two finite float
        6-vectors or the phase is unknown (``update``'s checks then raise)."""
        law = self._laws.get(phase)
        t_a, w_a = mu_target, wrench
        if mode != SUPPORT:  # target, wrench and law unused
            t_a = w_a = self._no_rate
            law = self._laws["dsp"]
        elif law is None or not (
            type(t_a) is np.ndarray
            and type(w_a) is np.ndarray
            and t_a.dtype == w_a.dtype == _F8
            and t_a.shape == w_a.shape == (6,)
        ):
            return None
        row = np.empty(ROW_SIZE)
        if foot_tick(mode, t_a, w_a, self._row, self._params, dt, law, row) < 0:
            return None
        self._set(row, int(row[31]))
        return row[24:30]

    def hold(self) -> np.ndarray:
        """Keep the offset this tick (δ̇ = 0): the foot's F/T reading is not trusted."""
        return self._tick(HOLD, self._no_rate, self._no_rate, "dsp", 1.0)

    @property
    def offset(self) -> np.ndarray:
        """The current offset δ (6,) in the sole frame (m, rad)."""
        return self._off.copy()

    @offset.setter
    def offset(self, value) -> None:
        row = self._row.copy()
        row[0:6] = floats6("offset", value)
        self._set(row, self.clamped)


class AdmittanceController:
    """Both feet (right, left), one ``FootAdmittance`` each."""

    def __init__(self, sole, config: AdmittanceConfig | None = None):
        self.config = config or AdmittanceConfig()
        self.right = FootAdmittance(sole, self.config)
        self.left = FootAdmittance(sole, self.config)

    def reset(self) -> None:
        self.right.reset()
        self.left.reset()

    def update(self, mu_c_R, mu_c_L, wrench_R, wrench_L, contact_R: bool, contact_L: bool, phase: str, dt: float):
        """Returns (offset_R (6,), offset_L (6,)) in the sole frames (m, rad)."""
        off_R = self.right.update(mu_c_R, wrench_R, contact_R, phase, dt)
        off_L = self.left.update(mu_c_L, wrench_L, contact_L, phase, dt)
        return off_R, off_L

    def tick(self, mu_c, wrenches, modes: tuple, phase: str, dt: float):
        """Both feet in one kernel call (``admittance_kernels.feet_tick``): mu_c, wrenches
        (2, 6) (right, left: targets and measured wrenches as in ``update``); modes: per
        foot "support" (``update`` in contact), "swing" (``update`` off contact) or
        "hold" (``FootAdmittance.hold``). Returns (offset_R, offset_L) as those would;
        anything the kernel does not take (other inputs, the "state" Jacobian) goes
        through them, with their errors."""
        R, L = self.right, self.left
        law = R._laws.get(phase)
        m_R, m_L = _MODES.get(modes[0]), _MODES.get(modes[1])
        if m_R is None or m_L is None:
            raise ValueError(f"modes must be two of {tuple(_MODES)}, got {modes!r}")
        if (
            law is not None
            and not R._state_jacobian
            and type(mu_c) is np.ndarray
            and type(wrenches) is np.ndarray
            and mu_c.dtype == wrenches.dtype == _F8
            and mu_c.shape == wrenches.shape == (2, 6)
            and type(dt) is float
            and 0.0 < dt < math.inf
        ):
            out = np.empty((2, ROW_SIZE))
            clamped = feet_tick(m_R, m_L, mu_c, wrenches, R._row, L._row, R._params, dt, law, out)
            if clamped >= 0:  # both feet's clamp masks (12 bits each)
                R._set(out[0], clamped & 4095)
                L._set(out[1], clamped >> 12)
                return out[0, 24:30], out[1, 24:30]
        offs = []
        for foot, m, mu, w in ((R, m_R, mu_c[0], wrenches[0]), (L, m_L, mu_c[1], wrenches[1])):
            offs.append(foot.hold() if m == HOLD else foot.update(mu, w, m == SUPPORT, phase, dt))
        return offs[0], offs[1]


_MODES = {"swing": LEAK, "support": SUPPORT, "hold": HOLD}
