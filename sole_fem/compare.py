"""FEM vs the linear sole models (``softsole compare``).

Sweeps, with the neo-Hookean contact FEM (:mod:`sole_fem.contact`):

1. F_z from 0.1 to 2 F_z0 at a centred CoP, flat ground: force–compression;
2. x_CoP across the footprint at 0.5, 1 and 1.5 F_z0 on flat ground and at F_z0 on
   gravel: CoP–tilt;
3. the rotational stiffness ∂x_CoP/∂θ_y (and ∂τ_y/∂θ_y) against F_z, flat ground;
4. the contact patch and pressure per bottom node on gravel at F_z0;

and compares each with (a) the constant J(μ0), (b) the paper's k_f = F_z/F_z0
(saturated to [0.5, 1.5], DSP), (c) the k_f law fitted to this FEM (table), and the
surrogate estimator.  J(μ0) and δ0 are recomputed on the sweep mesh so that the
comparison measures the models, not the mesh.  Writes PNGs, ``compare.json`` and
``compare.md`` (atomically) in the output folder.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .atomic import save_figure, write_text
from .model import SoleModel


def _save_plot(fig, ax, path: Path, xlabel: str, ylabel: str, title: str, legend: bool = True, **legend_kw) -> None:
    """Label ``ax``, give it a legend (``legend_kw``: its keyword arguments), lay
    ``fig`` out and save it to ``path`` (110 dpi)."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if legend:
        ax.legend(**legend_kw)
    ax.set_title(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def run_compare(out, quick=False, gravel_seed=0, progress=True) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from tqdm import tqdm

    from .contact import SoleContact
    from .estimator import SurrogateEstimator
    from .ground import GravelGround
    from .linearize import linearize, wrench_jacobian
    from .material import Material
    from .mesh import box_mesh
    from .model import dmu_dwrench

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    base = SoleModel.default()
    L, W, H, fz0 = base.length, base.width, base.thickness, base.fz0
    from .stiffness import DEFAULT_MESH

    mesh_div = (8, 5, 2) if quick else tuple(DEFAULT_MESH)
    mesh = box_mesh(L, W, H, *mesh_div)
    flat = SoleContact(mesh, Material(), model="neo_hookean")
    gravel = SoleContact(
        mesh, Material(), model="neo_hookean", ground=GravelGround(seed=gravel_seed, extent=(-0.15, 0.15, -0.1, 0.1))
    )
    fz_ratios = np.array([0.1, 0.5, 1.0, 2.0] if quick else [0.1, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0])
    cops = np.linspace(-0.8, 0.8, 3 if quick else 9) * L / 2
    cop_loads = [1.0] if quick else [0.5, 1.0, 1.5]
    k_ratios = np.array([0.5, 1.0, 2.0] if quick else [0.25, 0.5, 0.75, 1.0, 1.5, 2.0])
    n_total = 1 + len(fz_ratios) + len(cops) * (len(cop_loads) + 1) + 2 * len(k_ratios) + 1
    bar = tqdm(total=n_total, desc="softsole compare", disable=not progress)

    lin = linearize(flat, fz0=fz0)
    bar.update()
    sole = SoleModel(
        length=L, width=W, thickness=H, fz0=fz0, K6=base.K6, J=lin.J, delta0=lin.delta0, fz_law=base.fz_law
    )
    try:
        surrogate = SurrogateEstimator.load()
    except ValueError:
        surrogate = None
    J34 = sole.J[3, 4]

    def kf(fz, kind):
        return 1.0 if kind == "const" else sole.kf(fz, {"paper": "dsp", "fitted": "fitted"}[kind])

    models = ("const", "paper", "fitted")
    from .estimator import LinearEstimator

    estimators = {
        kind: LinearEstimator(sole, {"const": "const", "paper": "dsp", "fitted": "fitted"}[kind]) for kind in models
    }

    def tilt_model(kind, fz, xs):
        """θ_y (rad) of the linear model ``kind`` under F_z (N) and x_CoP = xs (m)."""
        return np.array([estimators[kind]([0, 0, fz, x, 0, 0])[4] for x in np.atleast_1d(xs)])

    # 1. force–compression
    dz_fem_list: list[float] = []
    for r in fz_ratios:
        dz_fem_list.append(flat.solve(mu=[0, 0, r * fz0, 0, 0, 0]).delta[2])
        bar.update()
    dz_fem = np.array(dz_fem_list)
    dz_lin = np.array([estimators["const"]([0, 0, r * fz0, 0, 0, 0])[2] for r in fz_ratios])
    dz_sur = np.array([surrogate([0, 0, r * fz0, 0, 0, 0])[2] for r in fz_ratios]) if surrogate else None

    # 2. CoP–tilt (θ_y against x_CoP)
    tilt: dict[str, np.ndarray] = {}
    for ground_name, sc, loads in (("flat", flat, cop_loads), ("gravel", gravel, [1.0])):
        for r in loads:
            th_list: list[float] = []
            prev = None
            for x in cops:
                prev = sc.solve(mu=[0, 0, r * fz0, x, 0, 0], init=prev)  # warm start along the sweep
                th_list.append(prev.delta[4])
                bar.update()
            tilt[f"{ground_name}@{r:g}Fz0"] = np.array(th_list)

    # 3. rotational stiffness against F_z
    rot_rows: list[list[float]] = []
    for r in k_ratios:
        res = flat.solve(mu=[0, 0, r * fz0, 0, 0, 0])
        Jw = wrench_jacobian(flat, res)
        Jm = dmu_dwrench(res.wrench) @ Jw
        rot_rows.append([Jm[3, 4], Jm[4, 3], Jw[4, 4], Jw[3, 3]])
        bar.update()
    rot = np.array(rot_rows)
    rot_g_rows: list[list[float]] = []
    for r in k_ratios:
        res = gravel.solve(mu=[0, 0, r * fz0, 0, 0, 0])
        Jw = wrench_jacobian(gravel, res)
        Jm = dmu_dwrench(res.wrench) @ Jw
        rot_g_rows.append([Jm[3, 4], Jm[4, 3], Jw[4, 4], Jw[3, 3], res.contact_fraction])
        bar.update()
    rot_g = np.array(rot_g_rows)

    # 4. gravel patch at nominal load
    g_res = gravel.solve(mu=[0, 0, fz0, 0, 0, 0])
    bar.update()
    bar.close()

    # ---- errors
    def stats(pred, ref, unit_scale):
        e = (np.asarray(pred) - np.asarray(ref)) * unit_scale
        return {"rms": float(np.sqrt(np.mean(e**2))), "max": float(np.max(np.abs(e)))}

    inner = np.abs(cops) <= 0.41 * L / 2
    errors: dict[str, dict[str, dict[str, float]]] = {
        "compression_mm": {},
        "tilt_flat_mrad": {},
        "tilt_flat_inner_mrad": {},
        "tilt_gravel_mrad": {},
        "dcop_dtheta_rel": {},
        "dcop_dtheta_gravel_rel": {},
    }
    for kind in models:
        errors["compression_mm"][kind] = stats(dz_lin, dz_fem, 1e3)  # k_f only scales rotations
        pf: list[np.ndarray] = []
        rf: list[np.ndarray] = []
        pg: list[np.ndarray] = []
        rg: list[np.ndarray] = []
        for key, th in tilt.items():
            r = float(key.split("@")[1][:-3])
            pred = tilt_model(kind, r * fz0, cops)
            (pg if key.startswith("gravel") else pf).append(pred)
            (rg if key.startswith("gravel") else rf).append(th)
        errors["tilt_flat_mrad"][kind] = stats(np.concatenate(pf), np.concatenate(rf), 1e3)
        errors["tilt_flat_inner_mrad"][kind] = stats(
            np.concatenate([v[inner] for v in pf]), np.concatenate([v[inner] for v in rf]), 1e3
        )
        errors["tilt_gravel_mrad"][kind] = stats(np.concatenate(pg), np.concatenate(rg), 1e3)
        pred_k = np.array([kf(r * fz0, kind) * J34 for r in k_ratios])
        errors["dcop_dtheta_rel"][kind] = stats(pred_k / rot[:, 0] - 1, 0 * pred_k, 1.0)
        errors["dcop_dtheta_gravel_rel"][kind] = stats(pred_k / rot_g[:, 0] - 1, 0 * pred_k, 1.0)
    if surrogate:
        errors["compression_mm"]["surrogate"] = stats(dz_sur, dz_fem, 1e3)
        for gname in ("flat", "gravel"):
            pr: list[list[float]] = []
            rf = []
            for key, th in tilt.items():
                if key.startswith(gname):
                    r = float(key.split("@")[1][:-3])
                    pr.append([surrogate([0, 0, r * fz0, x, 0, 0])[4] for x in cops])
                    rf.append(th)
            errors[f"tilt_{gname}_mrad"]["surrogate"] = stats(np.concatenate(pr), np.concatenate(rf), 1e3)
            if gname == "flat":
                errors["tilt_flat_inner_mrad"]["surrogate"] = stats(
                    np.concatenate([v[inner] for v in np.array(pr)]), np.concatenate([v[inner] for v in rf]), 1e3
                )

    # ---- plots
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(-dz_fem * 1e3, fz_ratios * fz0, "ko-", label="FEM (neo-Hookean, contact)")
    ax.plot(-dz_lin * 1e3, fz_ratios * fz0, "b--", label="J(μ0) (all linear models)")
    if dz_sur is not None:
        ax.plot(-dz_sur * 1e3, fz_ratios * fz0, "g:", label="surrogate")
    _save_plot(
        fig, ax, out / "force_compression.png", "compression −δ_z (mm)", "F_z (N)", "force–compression, flat ground"
    )

    fig, ax = plt.subplots(figsize=(7, 4.5))
    colors = {"const": "b", "paper": "r", "fitted": "m"}
    for key, th in tilt.items():
        r = float(key.split("@")[1][:-3])
        ax.plot(cops * 1e3, th * 1e3, "o-", label=f"FEM {key}")
        for kind in models:
            ax.plot(
                cops * 1e3,
                tilt_model(kind, r * fz0, cops) * 1e3,
                colors[kind] + "--",
                lw=0.8,
                label=f"{kind} @{r:g}Fz0" if key.startswith("flat") else None,
            )
    _save_plot(fig, ax, out / "cop_tilt.png", "x_CoP (mm)", "θ_y (mrad)", "CoP–tilt", fontsize=6, ncol=2)

    fig, ax = plt.subplots(figsize=(6, 4))
    fz_k = k_ratios * fz0
    ax.plot(fz_k, rot[:, 0], "ko-", label="FEM ∂x_CoP/∂θ_y, flat")
    ax.plot(fz_k, rot_g[:, 0], "ks:", label="FEM ∂x_CoP/∂θ_y, gravel")
    for kind in models:
        ax.plot(fz_k, [kf(f, kind) * J34 for f in fz_k], colors[kind] + "--", label=kind)
    title = "rotational stiffness (CoP coordinates) vs F_z"
    _save_plot(fig, ax, out / "rotational_stiffness.png", "F_z (N)", "∂x_CoP/∂θ_y (m/rad)", title)

    fig, ax = plt.subplots(figsize=(6, 4))
    xy = g_res.bottom_xy
    sc_ = ax.scatter(xy[:, 0] * 1e3, xy[:, 1] * 1e3, c=g_res.pressure / 1e3, s=30, cmap="viridis")
    ax.scatter(xy[~g_res.active, 0] * 1e3, xy[~g_res.active, 1] * 1e3, c="w", edgecolors="k", s=12)
    fig.colorbar(sc_, ax=ax, label="contact pressure (kPa)")
    ax.set_aspect("equal")
    title = f"gravel contact patch at F_z0 ({100 * g_res.contact_fraction:.0f} % of nodes)"
    _save_plot(fig, ax, out / "gravel_pressure.png", "x (mm)", "y (mm)", title, legend=False)

    result = {
        "command": "softsole compare --out DIR"
        + (" --quick" if quick else "")
        + (f" --seed {gravel_seed}" if gravel_seed else ""),
        "quick": bool(quick),
        "mesh": list(mesh_div),
        "fz0": fz0,
        "J_mu0": sole.J.tolist(),
        "delta0": sole.delta0.tolist(),
        "fz_ratios": fz_ratios.tolist(),
        "compression_fem_m": dz_fem.tolist(),
        "cops_m": cops.tolist(),
        "tilt_fem_rad": {k: v.tolist() for k, v in tilt.items()},
        "k_ratios": k_ratios.tolist(),
        "rot_fem": {
            "dxcop_dthy": rot[:, 0].tolist(),
            "dycop_dthx": rot[:, 1].tolist(),
            "dtauy_dthy": rot[:, 2].tolist(),
            "dtaux_dthx": rot[:, 3].tolist(),
        },
        "kf_fem": (rot[:, 0] / J34).tolist(),
        "rot_fem_gravel": {
            "dxcop_dthy": rot_g[:, 0].tolist(),
            "dycop_dthx": rot_g[:, 1].tolist(),
            "dtauy_dthy": rot_g[:, 2].tolist(),
            "dtaux_dthx": rot_g[:, 3].tolist(),
            "contact_fraction": rot_g[:, 4].tolist(),
        },
        "kf_fem_gravel": (rot_g[:, 0] / rot_g[np.argmin(abs(k_ratios - 1)), 0]).tolist(),
        "gravel": {
            "contact_fraction": g_res.contact_fraction,
            "delta": g_res.delta.tolist(),
            "max_pressure_Pa": float(g_res.pressure.max()),
        },
        "errors": errors,
    }
    write_text(out / "compare.json", json.dumps(result, indent=2) + "\n")
    lines = [
        "# softsole compare: nonlinear FEM vs linear sole models",
        "",
        f"Made by `{result['command']}`" + (" (quick: coarse mesh, few points)" if quick else "") + ".",
        "",
        f"Mesh {mesh_div}, F_z0 = {fz0:.2f} N. Errors against the neo-Hookean contact FEM.",
        "",
        *(
            ["**Quick run** (`--quick`: coarse mesh, few points, for tests): not the converged numbers.", ""]
            if quick
            else []
        ),
        "| quantity | " + " | ".join(errors["compression_mm"].keys()) + " |",
        "|---|" + "---|" * len(errors["compression_mm"]),
    ]
    for q, d in errors.items():
        cells = [f"{d[k]['rms']:.3g} / {d[k]['max']:.3g}" if k in d else "–" for k in errors["compression_mm"]]
        lines.append(f"| {q} (rms / max) | " + " | ".join(cells) + " |")
    lines += [
        "",
        "FEM k_f = (∂x_CoP/∂θ_y)(F_z) / (∂x_CoP/∂θ_y)(F_z0) at F_z/F_z0 = "
        + ", ".join(f"{r:g}: {k:.3f}" for r, k in zip(k_ratios, rot[:, 0] / J34)),
        "(paper: k_f = F_z/F_z0). Torque stiffness |∂τ_y/∂θ_y| (flat): "
        + ", ".join(f"{-v:.0f}" for v in rot[:, 2])
        + " N·m/rad.",
        "",
        "On gravel: k_f(FEM) = "
        + ", ".join(f"{r:g}: {k:.3f}" for r, k in zip(k_ratios, rot_g[:, 0] / rot_g[np.argmin(abs(k_ratios - 1)), 0]))
        + "; |∂τ_y/∂θ_y| = "
        + ", ".join(f"{-v:.0f}" for v in rot_g[:, 2])
        + " N·m/rad; contact "
        + ", ".join(f"{100 * c:.0f} %" for c in rot_g[:, 4])
        + " of the bottom nodes.",
        "",
        "Rows: compression (mm), θ_y over the CoP sweeps (mrad; 'inner': |x_CoP| ≤ 0.4 L/2), "
        "relative error of ∂x_CoP/∂θ_y against the FEM tangent at each F_z.",
        "",
    ]
    write_text(out / "compare.md", "\n".join(lines))
    return result
