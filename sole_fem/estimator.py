"""Online deformation estimators μ → δ (numpy only at run time).

μ = [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] (N, N, N, m, m, N·m) is the wrench the sole
exerts on the foot (foot axes, CoP in the foot's sole frame, see
:mod:`sole_fem.contact`); δ = [p, θ] (m, rad) the foot's sole-frame pose offset from
its unloaded rest pose.

- :class:`LinearEstimator` — the paper's model: δ = δ0 + J(F_z)⁻¹ (μ − μ0) with
  J(F_z) = ``SoleModel.J_at(F_z, phase)``.
- :class:`SurrogateEstimator` — an interpolation table of neo-Hookean contact FEM
  solves on flat ground (default mesh), valid over the envelope F_z ∈ (0, 2 F_z0]
  (2 F_z0 = M g), CoP and ground CoP within 85 % of the half length / width,
  |F_t| ≤ 0.4 F_z (friction limited), |Γ_z| ≤ 0.01 m · F_z.  Structure:

  * the table's coordinates are the *ground* CoP x_g = x_CoP − H F_x/F_z,
    y_g = y_CoP − H F_y/F_z (the shear's moment arm over the foam thickness H moves
    the pressure centre on the ground, which is what decides lift-off) and F_z;
  * at each node of a quadrant grid (the sole is mirror symmetric in x and y) it
    stores δ/F_z of the shear-free load (the response of a sole in unilateral contact
    with zero initial gap is nearly positively homogeneous in the load) and the local
    sensitivity ∂δ/∂(F_x, F_y, Γ_z) from the FEM tangent there (shear and yaw are
    taken to first order);
  * both are stored multiplied by ((1 − |x̂_g|)(1 − |ŷ_g|))², which removes the
    1/(distance to the edge)² growth of the tilt once the sole lifts off, and
    interpolated trilinearly.

  The table lives in ``data/soles/surrogate_default.npz`` with its held-out errors
  (``meta``); one evaluation is a few scalar operations and three small numpy calls.

``python -m sole_fem.estimator`` rebuilds the stored surrogate (about 300 FEM solves, 5-15 min on 2 cores).
"""

from __future__ import annotations

import json
from bisect import bisect_right
from pathlib import Path

import numpy as np

from .atomic import atomic_path
from .model import SoleModel

DEFAULT_SURROGATE = Path(__file__).resolve().parent.parent / "data" / "soles" / "surrogate_default.npz"
#: Envelope of the fit.
SHEAR_RATIO = 0.4
YAW_ARM = 0.01
COP_FRACTION = 0.85


def _check_mu(mu):
    mu = np.asarray(mu, dtype=float)
    if mu.shape != (6,) or not np.isfinite(mu).all():
        raise ValueError("mu must be 6 finite numbers [Fx, Fy, Fz (N), x_CoP, y_CoP (m), Gamma_z (N m)]")
    return mu


class LinearEstimator:
    """δ = δ0 + J(F_z)⁻¹ (μ − μ0), ``phase`` in {"const", "dsp", "ssp", "fitted"}
    ("const": J(μ0) itself)."""

    def __init__(self, sole: SoleModel, phase: str = "const"):
        if phase not in ("const", "dsp", "ssp", "fitted"):
            raise ValueError(f"phase must be const, dsp, ssp or fitted, got {phase!r}")
        if phase == "fitted" and not sole.has_fitted_law:
            raise ValueError("this sole model has no fitted F_z law; use phase const, dsp or ssp")
        self.sole, self.phase = sole, phase
        self._Jinv = np.linalg.inv(sole.J)
        self._d0 = sole.delta0.copy()
        self._mu0 = sole.mu0
        paper = sole.fz_law["paper"]
        self._kmin, self._kmax, self._kssp = (float(paper["kf_min"]), float(paper["kf_max"]), float(paper["kf_ssp"]))

    def _kf(self, fz: float) -> float:
        if self.phase == "dsp":
            return min(max(fz / self.sole.fz0, self._kmin), self._kmax)
        if self.phase == "ssp":
            return self._kssp
        return self.sole.kf(fz, "fitted")

    def __call__(self, mu) -> np.ndarray:
        mu = _check_mu(mu)
        d = self._Jinv @ (mu - self._mu0)
        if self.phase != "const":
            # J_at = J diag(1,1,1,k,k,k)  ⇒  J_at⁻¹ = diag(1,1,1,1/k,1/k,1/k) J⁻¹
            d[3:] /= self._kf(float(mu[2]))
        return self._d0 + d

    def mu_of_delta(self, delta) -> np.ndarray:
        """Forward model μ = μ0 + J (δ − δ0) (constant J)."""
        return self.sole.mu0 + self.sole.J @ (np.asarray(delta, float) - self.sole.delta0)


def _ground_cop(mu, H):
    """CoP of the wrench moved to the ground plane, H below the sole frame (m)."""
    fx, fy, fz, x, y, _ = mu
    return x - H * fx / fz, y - H * fy / fz


#: Quadrant grid of the table: ground CoP in units of the half length / half width,
#: F_z in units of F_z0.
GRID_X = (0.0, 0.15, 0.3, 0.45, 0.6, 0.7, 0.8, 0.85)
GRID_Y = (0.0, 0.2, 0.4, 0.55, 0.7, 0.8, 0.85)
GRID_F = (0.1, 0.5, 1.0, 1.5, 2.0)


def _edge_weight(ax, ay):
    """m = ((1 − |x̂_g|)(1 − |ŷ_g|))²: the table stores m·(δ/F_z) and m·S, which stay
    smooth up to the edges although δ itself grows like 1/(distance to the edge)² once
    the sole lifts off (a rigid plate on a tensionless elastic bed)."""
    return ((1.0 - ax) * (1.0 - ay)) ** 2


#: Mirror signs of δ = [p, θ] under x → −x and y → −y (θ is a pseudovector).
_MX = np.array([-1, 1, 1, 1, -1, -1.0])
_MY = np.array([1, -1, 1, -1, 1, -1.0])


class SurrogateEstimator:
    """Interpolation table of nonlinear-FEM solves (see module docstring).

    ``table`` (nx, ny, nf, 24): at each grid node (x̂_g, ŷ_g, f̂) with x̂_g ≥ 0, ŷ_g ≥ 0,
    the 6×4 matrix [δ/F_z | S] (row-major) times the edge weight m (:func:`_edge_weight`):
    δ/F_z (m/N, rad/N) of the shear-free, yaw-free load, S the 6×3 sensitivity
    ∂δ/∂(F_x, F_y, Γ_z) at constant F_z and ground CoP.  Then
    δ = m⁻¹ [δ/F_z | S] · [F_z, F_x, F_y, Γ_z] (mirrored into the other quadrants).
    """

    def __init__(self, table, length, width, thickness, fz0, grid=(GRID_X, GRID_Y, GRID_F), meta=None):
        self.grid = tuple(np.asarray(g, float) for g in grid)
        shape = tuple(len(g) for g in self.grid) + (24,)
        self.table = np.asarray(table, float)
        if self.table.shape != shape:
            raise ValueError(f"surrogate table must have shape {shape}, got {self.table.shape}")
        if not np.all(np.isfinite(self.table)):
            raise ValueError("surrogate table must be finite")
        self.length, self.width, self.thickness, self.fz0 = (float(length), float(width), float(thickness), float(fz0))
        self.meta = dict(meta or {})
        self._flat = self.table.reshape(-1, 24)
        nx, ny, nf = shape[:3]
        self._masks = (np.ones(6), _MX, _MY, _MX * _MY)
        # per grid cell, the 8 corner rows stacked: one view per evaluation
        c8 = np.array([a * ny * nf + b * nf + c for a in (0, 1) for b in (0, 1) for c in (0, 1)])
        base = (
            np.arange(nx - 1)[:, None, None] * ny * nf
            + np.arange(ny - 1)[None, :, None] * nf
            + np.arange(nf - 1)[None, None, :]
        )
        self._cells = np.ascontiguousarray(self._flat[base[..., None] + c8])  # (nx-1, ny-1, nf-1, 8, 24)
        self._corners = np.array([a * ny * nf + b * nf + c for a in (0, 1) for b in (0, 1) for c in (0, 1)])
        self._hi = (float(self.grid[0][-1]), float(self.grid[1][-1]), float(self.grid[2][-1]))
        self._scale = (2 / self.length, 2 / self.width, 1 / self.fz0)
        self._gl = tuple(g.tolist() for g in self.grid)
        self._strides = (ny * nf, nf, 1)

    def __call__(self, mu) -> np.ndarray:
        """δ (m, rad) for μ = [F_x, F_y, F_z, x_CoP, y_CoP, Γ_z] (N, m, N·m); zero for
        F_z ≤ 0 (no contact, no deformation).  Outside the grid the table is clamped."""
        fx, fy, fz, x, y, gz = mu.tolist() if isinstance(mu, np.ndarray) else (float(v) for v in mu)
        if not fz > 0:
            return np.zeros(6)
        H = self.thickness
        xg = x - H * fx / fz
        yg = y - H * fy / fz
        sx = 1.0 if xg >= 0 else -1.0
        sy = 1.0 if yg >= 0 else -1.0
        ax = min(abs(xg) * self._scale[0], self._hi[0])
        ay = min(abs(yg) * self._scale[1], self._hi[1])
        # trilinear weights on the (non-uniform) grid, python scalars
        idx = []
        for z, g in ((ax, self._gl[0]), (ay, self._gl[1]), (fz * self._scale[2], self._gl[2])):
            if z <= g[0]:
                idx.append((0, 0.0))
            elif z >= g[-1]:
                idx.append((len(g) - 2, 1.0))
            else:
                i = bisect_right(g, z) - 1
                idx.append((i, (z - g[i]) / (g[i + 1] - g[i])))
        (i, tx), (j, ty), (k, tf) = idx
        m = 1.0 / ((1.0 - ax) * (1.0 - ay)) ** 2
        ux, uy, uf = (1.0 - tx) * m, 1.0 - ty, 1.0 - tf
        tx *= m
        w = np.array(
            [
                ux * uy * uf,
                ux * uy * tf,
                ux * ty * uf,
                ux * ty * tf,
                tx * uy * uf,
                tx * uy * tf,
                tx * ty * uf,
                tx * ty * tf,
            ]
        )
        v = w @ self._cells[i, j, k]
        d = v.reshape(6, 4) @ np.array([fz, sx * fx, sy * fy, sx * sy * gz])
        return d * self._masks[(sx < 0) + 2 * (sy < 0)]

    def save(self, path=DEFAULT_SURROGATE):
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez(
                tmp,
                table=self.table,
                gx=self.grid[0],
                gy=self.grid[1],
                gf=self.grid[2],
                dims=np.array([self.length, self.width, self.thickness, self.fz0]),
                meta=np.array(json.dumps(self.meta)),
            )

    @classmethod
    def load(cls, path=DEFAULT_SURROGATE) -> SurrogateEstimator:
        path = Path(path)
        if not path.exists():
            raise ValueError(f"surrogate file not found: {path} (build it: python -m sole_fem.estimator)")
        try:
            d = np.load(path, allow_pickle=False)
            L, W, H, fz0 = d["dims"]
            table, grid, meta = d["table"], (d["gx"], d["gy"], d["gf"]), json.loads(str(d["meta"]))
        except (KeyError, ValueError, OSError) as exc:
            raise ValueError(
                f"{path} is not a surrogate table file ({exc}); rebuild it: python -m sole_fem.estimator"
            ) from None
        return cls(table, L, W, H, fz0, grid=grid, meta=meta)


def sample_envelope(n, seed, length, width, fz_max, fz_min_frac=0.05, thickness=0.02):
    """n random μ over the envelope (seeded): F_z uniform in [fz_min_frac, 1] fz_max,
    |F_t| ≤ SHEAR_RATIO F_z, |Γ_z| ≤ YAW_ARM F_z, and both the CoP and the ground CoP
    within COP_FRACTION of the half length / width (rejection sampling)."""
    rng = np.random.default_rng(seed)
    rows = []
    while len(rows) < n:
        fz = rng.uniform(fz_min_frac, 1.0) * fz_max
        x = rng.uniform(-1, 1) * COP_FRACTION * length / 2
        y = rng.uniform(-1, 1) * COP_FRACTION * width / 2
        ang = rng.uniform(0, 2 * np.pi)
        r = SHEAR_RATIO * np.sqrt(rng.uniform(0, 1))
        g = rng.uniform(-1, 1) * YAW_ARM
        mu = np.array([r * np.cos(ang) * fz, r * np.sin(ang) * fz, fz, x, y, g * fz])
        xg, yg = _ground_cop(mu, thickness)
        if abs(xg) <= COP_FRACTION * length / 2 and abs(yg) <= COP_FRACTION * width / 2:
            rows.append(mu)
    return np.array(rows)


def fem_deltas(sc, mus, progress=True):
    """δ of each μ by the nonlinear contact FEM ``sc`` (a SoleContact)."""
    from tqdm import tqdm

    out = []
    for mu in tqdm(mus, desc="FEM solves", disable=not progress):
        out.append(sc.solve(mu=mu).delta)
    return np.array(out)


def build_table(sc, length, width, thickness, fz0, grid=(GRID_X, GRID_Y, GRID_F), progress=True):
    """The surrogate table by FEM solves of ``sc`` (a SoleContact) at every grid node
    and the local tangent there (:func:`sole_fem.linearize.wrench_jacobian`)."""
    from tqdm import tqdm

    from .linearize import wrench_jacobian
    from .model import dmu_dwrench

    gx, gy, gf = (np.asarray(g, float) for g in grid)
    table = np.zeros((len(gx), len(gy), len(gf), 24))
    nodes = [(i, j, k) for i in range(len(gx)) for j in range(len(gy)) for k in range(len(gf))]
    prev = None
    for i, j, k in tqdm(nodes, desc="surrogate table (FEM)", disable=not progress):
        fz = gf[k] * fz0
        mu = np.array([0.0, 0.0, fz, gx[i] * length / 2, gy[j] * width / 2, 0.0])
        res = sc.solve(mu=mu, init=prev)  # warm start from the neighbouring node
        prev = res
        Jm = dmu_dwrench(res.wrench) @ wrench_jacobian(sc, res)
        Dinv = np.linalg.inv(Jm)  # ∂δ/∂μ at constant top CoP
        S = np.column_stack(
            [Dinv[:, 0] + Dinv[:, 3] * thickness / fz, Dinv[:, 1] + Dinv[:, 4] * thickness / fz, Dinv[:, 5]]
        )
        m = _edge_weight(gx[i], gy[j])
        table[i, j, k] = (m * np.column_stack([res.delta / fz, S])).ravel()
    return SurrogateEstimator(table, length, width, thickness, fz0, grid=(gx, gy, gf))


def surrogate_errors(est, mus, deltas):
    """Per-component max and RMS absolute error (m, rad) and the max error relative to
    each component's range over the samples."""
    pred = np.array([est(m) for m in mus])
    err = pred - deltas
    rng = np.ptp(deltas, axis=0) + 1e-300
    return {
        "max_abs": np.abs(err).max(axis=0).tolist(),
        "rms": np.sqrt((err**2).mean(axis=0)).tolist(),
        "max_rel_range": (np.abs(err).max(axis=0) / rng).tolist(),
    }


def build_default(n_test=30, mesh=None, seed=0, out=DEFAULT_SURROGATE, progress=True):
    """Build the stored surrogate on the default mesh and measure it on ``n_test``
    held-out random solves over the envelope (seed ``seed``)."""
    from .contact import SoleContact
    from .material import Material
    from .mesh import box_mesh
    from .stiffness import DEFAULT_MESH

    sole = SoleModel.default()
    mesh = tuple(mesh or DEFAULT_MESH)
    sc = SoleContact(box_mesh(sole.length, sole.width, sole.thickness, *mesh), Material(), model="neo_hookean")
    est = build_table(sc, sole.length, sole.width, sole.thickness, sole.fz0, progress=progress)
    mus = sample_envelope(n_test, seed, sole.length, sole.width, 2 * sole.fz0, thickness=sole.thickness)
    d = fem_deltas(sc, mus, progress=progress)
    errs = surrogate_errors(est, mus, d)
    lin = {}
    for phase in ("const", "dsp", "fitted"):
        e = LinearEstimator(sole, phase)
        lin[phase] = np.abs(np.array([e(m) for m in mus]) - d).max(axis=0).tolist()
    est.meta = {
        "mesh": list(mesh),
        "n_test": n_test,
        "seed": seed,
        "held_out": errs,
        "linear_max_abs": lin,
        "envelope": {
            "fz_N": [0.05 * 2 * sole.fz0, 2 * sole.fz0],
            "cop_fraction": COP_FRACTION,
            "shear_ratio": SHEAR_RATIO,
            "yaw_arm_m": YAW_ARM,
            "note": "CoP and ground CoP within cop_fraction of the half length/width",
        },
    }
    est.save(out)
    return est, errs, lin


if __name__ == "__main__":  # pragma: no cover
    est, errs, lin = build_default()
    np.set_printoptions(precision=3)
    print("held-out surrogate max |err| (m, rad):", np.array(errs["max_abs"]))
    print("held-out surrogate rms |err| (m, rad):", np.array(errs["rms"]))
    for k, v in lin.items():
        print(f"held-out linear ({k}) max |err|:", np.array(v))
