"""Figure style shared by the figure scripts (one script per figure, so a figure's own look can change
without redoing the others; a change here restyles all of them on the next forced run)."""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")  # no display on the build machines
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

WALLS = ("smooth", "rough")
WALL_STYLE = {
    "smooth": {"color": "tab:blue", "marker": "o", "label": "smooth walls"},
    "rough": {"color": "tab:red", "marker": "s", "label": "rough walls"},
}
NO_OBSTACLE = {"color": "black", "marker": "x", "linestyle": "--"}

RC = {
    "figure.dpi": 100,
    "font.size": 9,
    "axes.labelsize": 10,
    "legend.fontsize": 7.5,
    "legend.frameon": False,
    "lines.linewidth": 1.2,
    "lines.markersize": 4.5,
    "errorbar.capsize": 2.5,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "savefig.bbox": "tight",
}


def apply():
    plt.rcParams.update(RC)


def panel_pair(width=7.0, height=3.0, sharey=False):
    """Two panels side by side, labelled (a) and (b) as in the paper."""
    apply()
    fig, axes = plt.subplots(1, 2, figsize=(width, height), sharey=sharey, constrained_layout=True)
    for ax, tag in zip(axes, "ab"):
        ax.text(0.02, 0.97, f"({tag})", transform=ax.transAxes, va="top", ha="left", fontweight="bold")
    return fig, axes


def h_o_colours(values):
    """One colour per obstacle placement (sequential, low = dark), keyed by the float value."""
    vals = sorted(v for v in values if not _is_none(v))
    cmap = plt.get_cmap("viridis")
    n = max(len(vals) - 1, 1)
    return {v: cmap(0.85 * i / n) for i, v in enumerate(vals)}


def h_o_text(h_o) -> str:
    if _is_none(h_o):
        return "no obstacle"
    return f"$h_o = {h_o:g}\\,d$"


def _is_none(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def errorbar(ax, x, y, yerr, **style):
    """Every plotted point carries its error bar; a NaN error (one set only) draws none."""
    yerr = np.where(np.isfinite(yerr), yerr, 0.0)
    return ax.errorbar(x, y, yerr=yerr, **style)


def save(fig, paths, dpi=200):
    """Write the figure to each path; the format follows the suffix (dpi matters for PNG only)."""
    for p in paths:
        fig.savefig(str(p), dpi=dpi)
    plt.close(fig)


def _h_o_of(df):
    return [None if lab == "none" else float(lab) for lab in df["h_o_label"]]


def profile_panels(profiles, column, ylabel):
    """Figs. 3 and 4: one panel per wall type, one curve per h_o plus the no-obstacle profile,
    legend in (b) as in the paper."""
    fig, axes = panel_pair(sharey=True)
    colours = h_o_colours([h for h in _h_o_of(profiles) if h is not None])
    for ax, walls in zip(axes, WALLS):
        p = profiles[profiles.walls == walls]
        for label, g in sorted(p.groupby("h_o_label"), key=lambda kv: _sort_key(kv[0])):
            g = g.sort_values("x_over_R")
            h = None if label == "none" else float(label)
            style = dict(NO_OBSTACLE) if h is None else {"color": colours[h], "marker": "o"}
            errorbar(ax, g["x_over_R"], g[column], g[f"{column}_sem"], label=h_o_text(h), **style)
        ax.set_xlabel("$x/R$")
        ax.set_title(WALL_STYLE[walls]["label"])
    axes[0].set_ylabel(ylabel)
    axes[1].legend(loc="best")
    return fig, axes


def _sort_key(label):
    return -1.0 if label == "none" else float(label)


def versus_h_o(ax, runs, column, reference=None):
    """One curve per wall type against h_o; with `reference`, the no-obstacle value of that column
    is drawn as a dashed line with its error band."""
    for walls in WALLS:
        r = runs[(runs.walls == walls) & (runs.h_o_label != "none")].sort_values("h_o")
        st = WALL_STYLE[walls]
        errorbar(ax, r["h_o"], r[column], r[f"{column}_sem"], color=st["color"], marker=st["marker"],
                 label=st["label"])
        if reference is not None:
            n = runs[(runs.walls == walls) & (runs.h_o_label == "none")].iloc[0]
            m, s = n[reference], n[f"{reference}_sem"] if np.isfinite(n[f"{reference}_sem"]) else 0.0
            ax.axhline(m, color=st["color"], linestyle="--", linewidth=1.0,
                       label=f"{st['label']}, no obstacle")
            ax.axhspan(m - s, m + s, color=st["color"], alpha=0.12, linewidth=0)
    ax.set_xlabel("$h_o/d$")
