"""The PNGs of a campaign's report: success per factor level, the push envelope, the
mismatch scatter (matplotlib, headless, written atomically)."""

from __future__ import annotations

import math
from pathlib import Path

from cosim.campaign.stats import cell_name, ok, wilson


def plot_factor(path, name, unit, bins, xs, numeric, rates):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    pos = list(xs) if numeric else list(range(len(bins)))
    for j, (c, kn) in enumerate(rates.items()):
        px, py, lo, hi = [], [], [], []
        for x, (k, n) in zip(pos, kn):
            if n == 0:
                continue
            a, b = wilson(k, n)
            px.append(x)
            py.append(k / n)
            lo.append(k / n - a)
            hi.append(b - k / n)
        shift = 0.0
        if len(pos) > 1 and len(rates) > 1:
            span = (max(pos) - min(pos)) / max(len(pos) - 1, 1)
            shift = (j - (len(rates) - 1) / 2) * 0.06 * span
        ax.errorbar([x + shift for x in px], py, yerr=[lo, hi], marker="o", capsize=3, label=cell_name(c))
    if not numeric:
        ax.set_xticks(pos, [b[0] for b in bins])
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel(name + (f" [{unit}]" if unit else ""))
    ax.set_ylabel("success rate (95 % Wilson)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return Path(path)


def plot_push(path, env, dirs, phases, cells):
    """Per phase: for each direction, a bar per cell up to the largest push survived
    and an x at the smallest push that failed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure

    panel = max(5.0, 0.45 * len(dirs) * len(cells) + 2.0)
    fig, axes = plt.subplots(1, len(phases), figsize=(panel * len(phases), 4.4), squeeze=False, sharey=True)
    width = 0.8 / max(len(cells), 1)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, ph in zip(axes[0], phases):
        for j, c in enumerate(cells):
            x = [i - 0.4 + width * (j + 0.5) for i in range(len(dirs))]
            big = [env.get((c, d, ph), (None, None))[0] for d in dirs]
            small = [env.get((c, d, ph), (None, None))[1] for d in dirs]
            color = colors[j % len(colors)]
            ax.bar(
                x,
                [0.0 if b is None else b for b in big],
                width=0.9 * width,
                color=color,
                alpha=0.7,
                label=f"{cell_name(c)}: survived",
            )
            ax.plot(
                x,
                [float("nan") if v is None else v for v in small],
                "x",
                color=color,
                markersize=9,
                markeredgewidth=2,
                label=f"{cell_name(c)}: failed",
            )
        ax.set_xticks(range(len(dirs)), dirs, fontsize=8)
        ax.set_title(f"phase {ph}", fontsize=9)
        ax.set_xlabel("push direction [deg] (0 forward, 90 left)")
        ax.grid(alpha=0.3, axis="y")
    axes[0][0].set_ylabel("push impulse [N·s]")
    top = axes[0][0].get_ylim()[1]
    axes[0][0].set_ylim(0.0, 1.35 * top)  # room for the legend
    axes[0][-1].legend(fontsize=7, loc="upper right", ncol=2)
    fig.suptitle("largest push survived (bars) and smallest push failed (x)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return Path(path)


def plot_mismatch(path, mism, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sole_fem.atomic import save_figure

    n = len(mism)
    pairs = [(mism[i], mism[j]) for i in range(n) for j in range(i + 1, n)] or [(mism[0], None)]
    cols = min(3, len(pairs))
    nrow = math.ceil(len(pairs) / cols)
    fig, axes = plt.subplots(nrow, cols, figsize=(4.0 * cols, 3.4 * nrow), squeeze=False)
    for ax, (a, b) in zip(axes.ravel(), pairs):
        for good, style in (
            (True, dict(marker="o", color="tab:green", label="walks")),
            (False, dict(marker="x", color="tab:red", label="fails")),
        ):
            sel = [r for r in rows if ok(r) == good and r.get("outcome") in ("success", "failed")]
            xs = [r.get(a.name) for r in sel]
            ys = [r.get(b.name) for r in sel] if b is not None else [int(good)] * len(sel)
            ax.scatter(xs, ys, s=14, alpha=0.7, linestyle="none", **style)
        ax.set_xlabel(a.name, fontsize=8)
        ax.set_ylabel(b.name if b is not None else "walks", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(pairs) :]:
        ax.axis("off")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return Path(path)
