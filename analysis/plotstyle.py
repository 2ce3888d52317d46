"""Figure style shared by the figure scripts (one script per figure, so a figure's own look can change
without redoing the others; a change here restyles all of them on the next forced run).

Conventions every figure keeps:
- the wall systems drawn are those of the data, in the config's order (`systems:`); smooth and rough
  keep WALL_STYLE, any other system gets the next colour and marker of SYSTEM_CYCLE and its config
  `label` (else its name);
- one marker per obstacle placement (h_o_markers, the same h_o the same marker in every figure), one
  colour per placement where curves are per h_o (h_o_colours);
- legends sit outside the axes (below the panels), so that none covers data;
- axes against h_o have their ticks at the data's h_o.
"""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")  # no display on the build machines
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

WALLS = ("smooth", "rough")
WALL_STYLE = {
    "smooth": {"color": "tab:blue", "marker": "o", "label": "smooth walls"},
    "rough": {"color": "tab:red", "marker": "s", "label": "rough walls"},
}
# further systems, in the order they come: colours and markers not used by WALL_STYLE
SYSTEM_CYCLE = (
    ("tab:green", "^"), ("tab:purple", "D"), ("tab:orange", "v"), ("tab:brown", "P"),
    ("tab:pink", "X"), ("tab:olive", "<"), ("tab:cyan", ">"), ("tab:gray", "h"),
)
NO_OBSTACLE = {"color": "black", "marker": "x", "linestyle": "--"}
# one marker per h_o, smallest h_o first ("x" is the no-obstacle marker, not among them)
H_O_MARKERS = ("o", "s", "^", "D", "v", "P", "<", ">", "h", "*", "p", "d")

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


# -- systems (wall types) ------------------------------------------------------------------------

def config_systems(sm) -> dict:
    """The `systems` mapping of a Snakemake job's config (name -> {count, front, rear[, label]});
    empty when the job has none (a figure script run by hand)."""
    cfg = getattr(sm, "config", None) or {}
    return dict(cfg.get("systems") or {})


def system_styles(present=None, systems=None) -> dict:
    """name -> {color, marker, label} for the systems to draw, in order.

    `systems`: the config's mapping (its order and labels); `present`: the wall names in the data
    (None: all of the config's). Drawn: the config's systems that are present, then any present that
    the config lacks (smooth and rough first). Smooth and rough keep WALL_STYLE; every other system
    gets the next entry of SYSTEM_CYCLE in that order, whichever of them the data hold, so a system
    keeps its colour from figure to figure."""
    systems = dict(systems or {})
    present_list = list(dict.fromkeys(str(p) for p in present)) if present is not None else None
    known = list(systems)
    extra = [w for w in (present_list or []) if w not in systems]
    extra.sort(key=lambda w: (WALLS.index(w) if w in WALLS else len(WALLS), w))
    order = known + extra
    styles, k = {}, 0
    for name in order:
        cfg = systems.get(name) or {}
        if name in WALL_STYLE:
            st = dict(WALL_STYLE[name])
        else:
            colour, marker = SYSTEM_CYCLE[k % len(SYSTEM_CYCLE)]
            k += 1
            st = {"color": colour, "marker": marker, "label": str(name)}
        if isinstance(cfg, dict) and cfg.get("label"):
            st["label"] = str(cfg["label"])
        styles[name] = st
    if present_list is not None:
        styles = {n: s for n, s in styles.items() if n in present_list}
    return styles


def system_label(name, systems=None) -> str:
    return system_styles([name], systems)[name]["label"]


# -- obstacle placements ------------------------------------------------------------------------

def _placements(values):
    return sorted({float(v) for v in values if not _is_none(v)})


def h_o_colours(values):
    """One colour per obstacle placement (sequential, low = dark), keyed by the float value."""
    vals = _placements(values)
    cmap = plt.get_cmap("viridis")
    n = max(len(vals) - 1, 1)
    return {v: cmap(0.85 * i / n) for i, v in enumerate(vals)}


def h_o_markers(values):
    """One marker per obstacle placement (smallest h_o first), keyed by the float value: the same
    placements give the same markers in every figure."""
    return {v: H_O_MARKERS[i % len(H_O_MARKERS)] for i, v in enumerate(_placements(values))}


def h_o_text(h_o) -> str:
    if _is_none(h_o):
        return "no obstacle"
    return f"$h_o = {h_o:g}\\,d$"


def h_o_ticks(ax, values):
    """x ticks at the data's placements, labelled with their values."""
    vals = _placements(values)
    if not vals:
        return
    ax.set_xticks(vals)
    ax.set_xticklabels([f"{v:g}" for v in vals])
    ax.minorticks_off()
    pad = 0.08 * (vals[-1] - vals[0]) if len(vals) > 1 else 1.0
    ax.set_xlim(vals[0] - pad, vals[-1] + pad)


def _is_none(v) -> bool:
    return v is None or (isinstance(v, str) and v == "none") or (isinstance(v, float) and math.isnan(v))


# -- layout -------------------------------------------------------------------------------------

def panels(n, width_each=3.5, height=3.0, sharey=False):
    """n panels side by side, labelled (a), (b), ... above their top-left corner (outside the data)."""
    apply()
    n = max(int(n), 1)
    fig, axes = plt.subplots(1, n, figsize=(width_each * n, height), sharey=sharey, constrained_layout=True,
                             squeeze=False)
    axes = list(axes[0])
    for i, ax in enumerate(axes):
        ax.set_title(f"({chr(ord('a') + i)})", loc="left", fontweight="bold")
    return fig, axes


def panel_pair(width=7.0, height=3.0, sharey=False):
    """Two panels side by side, labelled (a) and (b) as in the paper."""
    return panels(2, width / 2, height, sharey)


def legend_below(fig, groups, rows=None):
    """One legend for the whole figure, below its panels, so that it covers no data.

    `groups`: lists of handles (each with its label; a tuple of artists drawn as one entry may carry
    it as `_Labelled`), or one flat list. Each group fills whole columns of `rows` entries (default:
    the first group's length where there are several groups, else one row); duplicate labels are
    dropped, the first handle kept."""
    if groups and (isinstance(groups[0], _Labelled) or not isinstance(groups[0], (list, tuple))):
        groups = [groups]
    seen, cleaned = set(), []
    for g in groups:
        keep = []
        for h in g:
            lab = h.get_label()
            if lab and not lab.startswith("_") and lab not in seen:
                seen.add(lab)
                keep.append(h)
        if keep:
            cleaned.append(keep)
    if not cleaned:
        return None
    if rows is None:
        rows = len(cleaned[0]) if len(cleaned) > 1 else 1
    rows = max(int(rows), 1)
    handles, labels = [], []
    for g in cleaned:
        cols = -(-len(g) // rows)
        for i in range(cols * rows):   # column-major: pad the group's last column with blanks
            if i < len(g):
                handles.append(g[i])
                labels.append(g[i].get_label())
            else:
                handles.append(Line2D([], [], linestyle="none", marker="none"))
                labels.append("")
    ncol = len(handles) // rows
    return fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=ncol,
                      bbox_transform=fig.transFigure)


def data_scale(values, decades=1.0) -> str:
    """'log' where the positive values span more than `decades` decades, else 'linear' (a log axis
    over less than a decade shows a tick or two and hides the spacing)."""
    v = np.asarray([x for x in np.ravel(values) if np.isfinite(x)], dtype=float)
    if len(v) == 0 or (v <= 0).any():
        return "linear"
    return "log" if np.log10(v.max() / v.min()) > decades else "linear"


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


def _sort_key(label):
    return -1.0 if label == "none" else float(label)


# -- the figures' common plots ------------------------------------------------------------------

def profile_panels(profiles, column, ylabel, systems=None):
    """Figs. 3 and 4: one panel per wall system, one curve per h_o (its colour and marker) plus the
    no-obstacle profile; one legend below the panels."""
    styles = system_styles(profiles["walls"].unique(), systems)
    fig, axes = panels(len(styles), sharey=True)
    placements = [h for h in _h_o_of(profiles) if h is not None]
    colours, markers = h_o_colours(placements), h_o_markers(placements)
    handles = {}
    for ax, (walls, st) in zip(axes, styles.items()):
        p = profiles[profiles.walls == walls]
        for label, g in sorted(p.groupby("h_o_label"), key=lambda kv: _sort_key(kv[0])):
            g = g.sort_values("x_over_R")
            h = None if label == "none" else float(label)
            style = dict(NO_OBSTACLE) if h is None else {"color": colours[h], "marker": markers[h]}
            errorbar(ax, g["x_over_R"], g[column], g[f"{column}_sem"], label=h_o_text(h), **style)
            handles.setdefault(_sort_key(label), Line2D([], [], label=h_o_text(h), **style))
        ax.set_xlabel("$x/R$")
        ax.set_title(st["label"])
    axes[0].set_ylabel(ylabel)
    legend_below(fig, [handles[k] for k in sorted(handles)])
    return fig, axes


def versus_h_o(ax, runs, column, reference=None, systems=None):
    """One curve per wall system against h_o (the system's colour, each point the marker of its h_o);
    with `reference`, the no-obstacle value of that column is drawn as a dashed line with its error
    band. Ticks at the data's h_o. Returns the legend's groups of handles (systems, no-obstacle
    lines, h_o markers) for legend_below."""
    styles = system_styles(runs["walls"].unique(), systems)
    placed = runs[runs.h_o_label != "none"]
    markers = h_o_markers(placed["h_o"])
    sys_handles, ref_handles = [], []
    for walls, st in styles.items():
        r = placed[placed.walls == walls].sort_values("h_o")
        if len(r):
            errorbar(ax, r["h_o"], r[column], r[f"{column}_sem"], color=st["color"], marker="none",
                     label="_nolegend_")
            for h, g in r.groupby("h_o"):
                ax.plot(g["h_o"], g[column], linestyle="none", marker=markers[float(h)], color=st["color"],
                        markeredgecolor=st["color"], zorder=3)
        sys_handles.append(Line2D([], [], color=st["color"], label=st["label"]))
        if reference is not None:
            n = runs[(runs.walls == walls) & (runs.h_o_label == "none")]
            if len(n):
                n = n.iloc[0]
                m = n[reference]
                s = n[f"{reference}_sem"] if np.isfinite(n[f"{reference}_sem"]) else 0.0
                ax.axhline(m, color=st["color"], linestyle="--", linewidth=1.0)
                ax.axhspan(m - s, m + s, color=st["color"], alpha=0.12, linewidth=0)
                ref_handles.append((Line2D([], [], color=st["color"], linestyle="--", linewidth=1.0),
                                    Patch(color=st["color"], alpha=0.12, linewidth=0)))
                ref_handles[-1] = _Labelled(ref_handles[-1], f"{st['label']}, no obstacle")
    h_o_handles = [Line2D([], [], color="0.25", marker=m, linestyle="none", label=h_o_text(h))
                   for h, m in markers.items()]
    ax.set_xlabel("$h_o/d$")
    h_o_ticks(ax, placed["h_o"])
    return [g for g in (sys_handles, ref_handles, h_o_handles) if g]


class _Labelled(tuple):
    """A tuple of artists drawn as one legend entry (HandlerTuple), with a label."""

    def __new__(cls, artists, label):
        t = super().__new__(cls, artists)
        t._label = label
        return t

    def get_label(self):
        return self._label
