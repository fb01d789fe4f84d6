"""The light sole model consumed by ``walking_control`` and ``cosim`` (numpy only).

Importing this module must not import scikit-fem (or anything heavy): the controller
only needs the serializable numbers below, produced offline by the FEM.

Frames, points and signs (see ``docs/sole_model.md``):

- Sole frame: origin at the **centre of the sole's top face** (where the foam is
  bonded to the rigid foot, the robot's ``r_sole`` / ``l_sole`` frame), x forward,
  y to the left, z up. The foam occupies z ∈ [−thickness, 0] when unloaded.
- ``K6`` (N/m, N, N·m/rad blocks): the wrench one must apply to the rigid top plate,
  reduced to the sole-frame origin, per unit plate displacement, order
  (x, y, z, rx, ry, rz). Symmetric positive definite.
- μ = [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] (N, N, N, m, m, N·m): the wrench the sole
  exerts on the foot; x_CoP = −τ_y / F_z and y_CoP = τ_x / F_z with τ the moment at the
  sole-frame origin (the CoP lies in the plane z = 0 of the sole frame), Γ_z the
  vertical moment at the CoP.
- δ = [p_x, p_y, p_z, θ_x, θ_y, θ_z] (m, rad): the pose offset of the foot's sole frame
  from its unloaded rest pose (small rotations).
- ``J`` = ∂μ/∂δ at μ0 = [0, 0, F_z0, 0, 0, 0]; ∂F_z/∂δ_z < 0, ∂x_CoP/∂θ_y > 0,
  ∂y_CoP/∂θ_x < 0.
- ``delta0``: δ under μ0 (δ0_z < 0, the foam is compressed).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import write_text
from .checks import number, positive
from .kf_law import KF_LAWS, kf_of, log_table

#: M g / 2 with M = 39 kg, g = 9.81 m/s²: the nominal vertical force per foot, N.
ROBOT_MASS = 39.0
GRAVITY = 9.81
FZ0_DEFAULT = ROBOT_MASS * GRAVITY / 2.0

PHASES = ("dsp", "ssp", "fitted")

#: The paper's F_z law: k_f = F_z / F_z0 saturated to [0.5, 1.5] in DSP, 0.9 in SSP.
PAPER_FZ_LAW = {"kf_min": 0.5, "kf_max": 1.5, "kf_ssp": 0.9}

DEFAULT_JSON = Path(__file__).resolve().parent.parent / "data" / "soles" / "default.json"


def _as_matrix(name: str, value, shape) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape {shape}: {exc}") from None
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite numbers")
    return arr


def mu_of_wrench(wrench) -> np.ndarray:
    """μ = [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] from a wrench [F, τ] at the sole-frame
    origin (N, N·m). The CoP is in the plane z = 0; Γ_z is the vertical moment at it.
    Requires F_z > 0."""
    w = _as_matrix("wrench", wrench, (6,))
    fx, fy, fz, tx, ty, tz = w
    if fz <= 0:
        raise ValueError(f"the CoP needs a positive normal force F_z, got {fz!r} N")
    x = -ty / fz
    y = tx / fz
    return np.array([fx, fy, fz, x, y, tz - (x * fy - y * fx)])


def wrench_of_mu(mu) -> np.ndarray:
    """Inverse of :func:`mu_of_wrench`: the wrench [F, τ] at the sole-frame origin."""
    m = _as_matrix("mu", mu, (6,))
    fx, fy, fz, x, y, gz = m
    return np.array([fx, fy, fz, y * fz, -x * fz, gz + x * fy - y * fx])


def dmu_dwrench(wrench) -> np.ndarray:
    """Jacobian ∂μ/∂w (6×6) of :func:`mu_of_wrench` at the wrench w."""
    w = _as_matrix("wrench", wrench, (6,))
    fx, fy, fz, tx, ty, tz = w
    if fz <= 0:
        raise ValueError(f"the CoP needs a positive normal force F_z, got {fz!r} N")
    x, y = -ty / fz, tx / fz
    D = np.zeros((6, 6))
    D[0, 0] = D[1, 1] = D[2, 2] = 1.0
    # x = -ty/fz
    D[3, 2] = ty / fz**2
    D[3, 4] = -1.0 / fz
    # y = tx/fz
    D[4, 2] = -tx / fz**2
    D[4, 3] = 1.0 / fz
    # gz = tz - x fy + y fx
    D[5, 5] = 1.0
    D[5, 0] = y
    D[5, 1] = -x
    D[5, :] += -fy * D[3, :] + fx * D[4, :]
    return D


def _validate_fz_law(fz_law) -> dict:
    if not isinstance(fz_law, dict):
        raise ValueError(f"fz_law must be a dict, got {type(fz_law).__name__}")
    if "paper" not in fz_law:
        raise ValueError("fz_law must contain the 'paper' law {'kf_min', 'kf_max', 'kf_ssp'}")
    paper = fz_law["paper"]
    for key in ("kf_min", "kf_max", "kf_ssp"):
        if key not in paper:
            raise ValueError(f"fz_law['paper'] is missing {key!r}")
        positive(f"fz_law['paper'][{key!r}]", paper[key])
    if paper["kf_min"] > paper["kf_max"]:
        raise ValueError(f"fz_law['paper']: kf_min ({paper['kf_min']}) must not exceed kf_max ({paper['kf_max']})")
    fitted = fz_law.get("fitted")
    if fitted is not None:
        _validate_fitted(fitted)
    return fz_law


def _validate_fitted(fitted: dict) -> None:
    if not isinstance(fitted, dict):
        raise ValueError("fz_law['fitted'] must be a dict")
    kind = fitted.get("kind")
    if kind in ("table", "loglog_table"):
        r = _as_matrix(
            "fz_law['fitted']['fz_over_fz0']", fitted.get("fz_over_fz0"), (len(fitted.get("fz_over_fz0", [])),)
        )
        k = _as_matrix("fz_law['fitted']['kf']", fitted.get("kf"), r.shape)
        if r.size < 2 or np.any(np.diff(r) <= 0):
            raise ValueError("fz_law['fitted']['fz_over_fz0'] must have ≥ 2 strictly increasing values")
        if np.any(k <= 0):
            raise ValueError("fz_law['fitted']['kf'] values must be > 0")
        if kind == "loglog_table" and r[0] <= 0:
            raise ValueError("fz_law['fitted']['fz_over_fz0'] of a loglog_table must be > 0")
    elif kind == "power":
        for key in ("exponent", "kf_min", "kf_max"):
            if key not in fitted:
                raise ValueError(f"fz_law['fitted'] (power) is missing {key!r}")
        float(fitted["exponent"])
        positive("fz_law['fitted']['kf_min']", fitted["kf_min"])
        positive("fz_law['fitted']['kf_max']", fitted["kf_max"])
    else:
        raise ValueError(f"fz_law['fitted']['kind'] must be 'table', 'loglog_table' or 'power', got {kind!r}")


@dataclass
class SoleModel:
    """The linearized foam sole (see module docstring for frames and signs).

    Attributes:
        length, width, thickness: sole footprint (x, y) and foam thickness, m.
        fz0: nominal vertical force per foot, N (M g / 2).
        K6: 6×6 plate stiffness at the top-face centre (SI units).
        J: 6×6 ∂μ/∂δ at μ0.
        delta0: (6,) nominal deformation under μ0, m and rad.
        fz_law: ``{"paper": {"kf_min", "kf_max", "kf_ssp"}, "fitted": {...}}``; the
            fitted law is either ``{"kind": "table", "fz_over_fz0": [...], "kf": [...]}``
            (piecewise linear in F_z/F_z0, constant beyond the ends) or
            ``{"kind": "power", "exponent": p, "kf_min", "kf_max"}``
            (k_f = (F_z/F_z0)^p clipped). It is absent until fitted to the nonlinear FEM.
        meta: free-form provenance (material, mesh, method).
    """

    length: float
    width: float
    thickness: float
    fz0: float
    K6: np.ndarray
    J: np.ndarray
    delta0: np.ndarray
    fz_law: dict = field(default_factory=lambda: {"paper": dict(PAPER_FZ_LAW)})
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.length = positive("length", self.length)
        self.width = positive("width", self.width)
        self.thickness = positive("thickness", self.thickness)
        self.fz0 = positive("fz0", self.fz0)
        self.K6 = _as_matrix("K6", self.K6, (6, 6))
        self.J = _as_matrix("J", self.J, (6, 6))
        self.delta0 = _as_matrix("delta0", self.delta0, (6,))
        asym = np.max(np.abs(self.K6 - self.K6.T))
        if asym > 1e-6 * np.max(np.abs(self.K6)):
            raise ValueError(f"K6 must be symmetric (max |K6 - K6^T| = {asym:.3g})")
        if np.min(np.linalg.eigvalsh(0.5 * (self.K6 + self.K6.T))) <= 0:
            raise ValueError("K6 must be positive definite")
        if not self.J[2, 2] < 0:
            raise ValueError(f"J[2,2] = dF_z/dδ_z must be < 0 (pushing down raises F_z), got {self.J[2, 2]:.6g}")
        if not self.J[3, 4] > 0:
            raise ValueError(
                f"J[3,4] = dx_CoP/dθ_y must be > 0 (toe down moves the CoP forward), got {self.J[3, 4]:.6g}"
            )
        if not self.J[4, 3] < 0:
            raise ValueError(f"J[4,3] = dy_CoP/dθ_x must be < 0, got {self.J[4, 3]:.6g}")
        if not self.delta0[2] < 0:
            raise ValueError(f"delta0[2] (nominal compression) must be < 0 m, got {self.delta0[2]:.6g}")
        self.fz_law = _validate_fz_law(self.fz_law)
        if not isinstance(self.meta, dict):
            raise ValueError("meta must be a dict")

    # ------------------------------------------------------------------ laws
    @property
    def mu0(self) -> np.ndarray:
        """Nominal μ0 = [0, 0, F_z0, 0, 0, 0]."""
        return np.array([0.0, 0.0, self.fz0, 0.0, 0.0, 0.0])

    @property
    def has_fitted_law(self) -> bool:
        return self.fz_law.get("fitted") is not None

    def kf(self, fz: float, phase: str) -> float:
        """Rotational-stiffness factor k_f(F_z) (dimensionless).

        ``"dsp"``: F_z / F_z0 saturated to [kf_min, kf_max]; ``"ssp"``: kf_ssp
        (paper values 0.5, 1.5, 0.9); ``"fitted"``: the law fitted to the nonlinear FEM
        (a ``"table"`` is interpolated linearly in F_z, a ``"loglog_table"`` linearly in
        log k_f against log F_z — a piecewise power law, which follows k_f ≈ F_z0/F_z
        between its nodes; both are constant beyond their ends).
        ``fz`` in N.
        """
        if phase not in PHASES:
            raise ValueError(f"phase must be one of {PHASES}, got {phase!r}")
        if not (type(fz) is float and math.isfinite(fz)):  # else checked (and raised) in full
            fz = number("fz (N)", fz)
        return float(kf_of(fz, *self.kf_law(phase)))

    def kf_law(self, phase: str) -> tuple:
        """The arguments of ``kf_of`` after F_z for the phase's law: (code, p, xs, ys),
        p and the table nodes as lists of floats (read from ``fz_law`` at each call)."""
        if phase not in PHASES:
            raise ValueError(f"phase must be one of {PHASES}, got {phase!r}")
        paper = self.fz_law["paper"]
        p = [self.fz0, float(paper["kf_min"]), float(paper["kf_max"]), float(paper["kf_ssp"]), 0.0, 0.0, 0.0]
        if phase != "fitted":
            return KF_LAWS[phase], p, [0.0], [0.0]
        fitted = self.fz_law.get("fitted")
        if fitted is None:
            raise ValueError(
                "this sole model has no fitted F_z law (it was built from the linear FEM); use phase 'dsp' or 'ssp'"
            )
        kind = fitted["kind"]
        if kind == "power":
            p[4:] = float(fitted["exponent"]), float(fitted["kf_min"]), float(fitted["kf_max"])
            return KF_LAWS[kind], p, [0.0], [0.0]
        xs, ys = [float(v) for v in fitted["fz_over_fz0"]], [float(v) for v in fitted["kf"]]
        if kind == "loglog_table":  # piecewise power law between the nodes
            xs, ys = log_table(tuple(xs), tuple(ys))
        return KF_LAWS[kind], p, xs, ys

    def J_at(self, fz: float, phase: str) -> np.ndarray:
        """J(F_z) = J(μ0) · blockdiag(I₃, k_f(F_z) I₃) (``docs/sole_model.md``)."""
        k = self.kf(fz, phase)
        return self.J @ np.diag([1.0, 1.0, 1.0, k, k, k])

    def footprint_polygon(self) -> np.ndarray:
        """(4, 2) corners (x, y) of the rectangular footprint in the sole frame, m,
        counter-clockwise from the rear right."""
        a, b = self.length / 2.0, self.width / 2.0
        return np.array([[-a, -b], [a, -b], [a, b], [-a, b]])

    # -------------------------------------------------------------- builders
    @classmethod
    def from_K6(
        cls,
        K6,
        fz0: float,
        length: float,
        width: float,
        thickness: float,
        delta0=None,
        fz_law: dict | None = None,
        meta: dict | None = None,
    ) -> SoleModel:
        """Build J from the plate stiffness K6 and the preload by the chain rule.

        A linear sole exerts on the foot w(δ) = w0 − K6 (δ − δ0), with w0 the nominal
        wrench [0, 0, F_z0, 0, 0, 0] at the sole-frame origin. Then
        J = ∂μ/∂w(w0) · (−K6): the translational rows are −K6 rows, the x_CoP row
        +K6[4, :]/F_z0, the y_CoP row −K6[3, :]/F_z0, the Γ_z row −K6[5, :].
        ``delta0`` defaults to −K6⁻¹ w0 (linear elastic, no lift-off).
        """
        K6 = _as_matrix("K6", K6, (6, 6))
        fz0 = positive("fz0", fz0)
        w0 = np.array([0.0, 0.0, fz0, 0.0, 0.0, 0.0])
        J = dmu_dwrench(w0) @ (-K6)
        if delta0 is None:
            try:
                delta0 = -np.linalg.solve(K6, w0)
            except np.linalg.LinAlgError:
                raise ValueError("K6 is singular: it must be positive definite") from None
        return cls(
            length=length,
            width=width,
            thickness=thickness,
            fz0=fz0,
            K6=K6,
            J=J,
            delta0=delta0,
            fz_law=fz_law if fz_law is not None else {"paper": dict(PAPER_FZ_LAW)},
            meta=meta or {},
        )

    # ----------------------------------------------------------------- JSON
    def to_dict(self) -> dict:
        return {
            "length": self.length,
            "width": self.width,
            "thickness": self.thickness,
            "fz0": self.fz0,
            "K6": self.K6.tolist(),
            "J": self.J.tolist(),
            "delta0": self.delta0.tolist(),
            "fz_law": json.loads(json.dumps(self.fz_law)),
            "meta": json.loads(json.dumps(self.meta)),
        }

    @classmethod
    def from_dict(cls, data: dict) -> SoleModel:
        if not isinstance(data, dict):
            raise ValueError("a sole model must be a JSON object")
        required = ("length", "width", "thickness", "fz0", "K6", "J", "delta0")
        missing = [k for k in required if k not in data]
        if missing:
            raise ValueError(f"sole model is missing keys {missing}")
        allowed = set(required) | {"fz_law", "meta"}
        unknown = set(data) - allowed
        if unknown:
            raise ValueError(f"unknown sole model keys {sorted(unknown)}; allowed: {sorted(allowed)}")
        kwargs = {k: data[k] for k in required}
        if "fz_law" in data:
            kwargs["fz_law"] = data["fz_law"]
        if "meta" in data:
            kwargs["meta"] = data["meta"]
        return cls(**kwargs)

    def to_json(self, path) -> None:
        """Write atomically (temp file in the same folder, then ``os.replace``)."""
        write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def from_json(cls, path) -> SoleModel:
        """Read a sole model file; every error (``sole_fem.errors.InputError``, a
        ``ValueError``) names the file."""
        from .errors import InputError

        path = Path(path)
        try:
            text = path.read_text()
        except FileNotFoundError:
            raise InputError(f"sole model file not found: {path}") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(
                f"sole model file {path} cannot be read: {getattr(exc, 'strerror', None) or exc}"
            ) from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"sole model file {path} is not valid JSON: {exc}") from None
        try:
            return cls.from_dict(data)
        except (TypeError, ValueError) as exc:
            raise InputError(f"sole model file {path}: {exc}") from None

    @classmethod
    def default(cls) -> SoleModel:
        """The project's default sole (``data/soles/default.json``)."""
        return cls.from_json(DEFAULT_JSON)
