"""Fig. 1, the front view of the flowing silo, from a full snapshot (workflow/scripts/fig1.py calls
`draw`): grains coloured by speed, the obstacle and the geometry drawn: W, D (aperture), d_o and h_o
as dimension arrows above the grains (the obstacle's outline and extents from the bumps the solver
laid, any shape), the re-entry line y = exit_y. The title says what is shown (walls, h_o) from the
snapshot's parameters."""
import math

import matplotlib.patheffects as pe
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import EllipseCollection

from analysis import plotstyle
from analysis.h5md import SampleSet


def draw(snapshot, opts, systems, paths, dpi):
    """Fig. 1 from the snapshot file into `paths` (PNG, PDF); opts: the config's figures.fig1
    (y_max: the top of the view); systems: the config's, to name the snapshot's walls."""
    s = SampleSet(snapshot)
    p = s.parameters
    snap = s.snapshot(-1)
    W, D, exit_y = float(p["width"]), float(p["aperture"]), float(p["exit_y"])
    y_max = float(opts.get("y_max", 60.0))


    def walls_text():
        """The wall system of the snapshot: the config's system with its front/rear friction (and grain
        count, where two share the friction), else the friction itself."""
        front, rear = float(p.get("mu_front", math.nan)), float(p.get("mu_rear", math.nan))
        match = [n for n, c in systems.items()
                 if math.isclose(float(c["front"]), front, abs_tol=1e-9) and math.isclose(float(c["rear"]), rear, abs_tol=1e-9)]
        if len(match) > 1:
            match = [n for n in match if int(systems[n]["count"]) == int(p.get("grain_count", -1))] or match[:1]
        if match:
            return plotstyle.system_label(match[0], systems)
        return rf"walls $\mu_{{front}} = {front:g}$, $\mu_{{rear}} = {rear:g}$"


    pos, d = snap["position"], snap["diameter"]
    speed = np.linalg.norm(snap["velocity"], axis=1)
    shown = (pos[:, 1] >= exit_y - 1) & (pos[:, 1] <= y_max + 1)

    plotstyle.apply()
    width_in = 5.0
    fig, ax = plt.subplots(figsize=(width_in, width_in * (y_max - exit_y + 4) / (W + 14)), constrained_layout=True)
    grains = EllipseCollection(d[shown], d[shown], np.zeros(shown.sum()), units="xy",
                               offsets=pos[shown, :2], offset_transform=ax.transData,
                               array=speed[shown], cmap="viridis", linewidths=0, zorder=2)
    ax.add_collection(grains)
    fig.colorbar(grains, ax=ax, shrink=0.6, label=r"speed $|v|\ /\ \sqrt{gd}$")

    # dimension arrows and their labels are drawn above the grains, with a white halo / background
    Z_ARROW, Z_TEXT = 8, 9
    HALO = [pe.withStroke(linewidth=3.2, foreground="white")]
    BOX = {"facecolor": "white", "edgecolor": "none", "alpha": 0.9, "pad": 1.2, "boxstyle": "round,pad=0.2"}


    def dimension(x0, y0, x1, y1, text, tx, ty, **text_kw):
        a = ax.annotate("", xy=(x1, y1), xytext=(x0, y0), zorder=Z_ARROW,
                        arrowprops={"arrowstyle": "<|-|>", "lw": 1.0, "color": "black", "shrinkA": 0, "shrinkB": 0,
                                    "mutation_scale": 8})
        a.arrow_patch.set_path_effects(HALO)
        ax.text(tx, ty, text, zorder=Z_TEXT, fontsize=9, bbox=BOX, **{"ha": "center", "va": "center", **text_kw})


    # walls: sides, base either side of the aperture, and the re-entry line
    wall = {"color": "black", "linewidth": 1.5, "zorder": 4}
    ax.plot([-W / 2, -W / 2], [0, y_max], **wall)
    ax.plot([W / 2, W / 2], [0, y_max], **wall)
    ax.plot([-W / 2, -D / 2], [0, 0], **wall)
    ax.plot([D / 2, W / 2], [0, 0], **wall)
    ax.axhline(exit_y, color="0.5", linestyle=":", linewidth=0.8, zorder=1)
    ax.text(-W / 2, exit_y + 0.3, "re-entry at the top", fontsize=7, color="0.3", va="bottom", zorder=Z_TEXT,
            bbox={**BOX, "alpha": 0.7})

    span = y_max - exit_y
    # W: across the silo near the top of the view
    y_w = y_max - 0.05 * span
    dimension(-W / 2, y_w, W / 2, y_w, f"$W = {W:g}\\,d$", 0.0, y_w)
    # D: between the aperture's edges, just below the base
    y_d = -0.035 * span
    dimension(-D / 2, y_d, D / 2, y_d, f"$D = {D:g}\\,d$", D / 2 + 0.6, y_d, ha="left")

    title = f"Front view, {walls_text()}"
    obstacle = s.obstacle()
    if obstacle is not None:
        b = obstacle["position"]
        ax.add_collection(EllipseCollection(obstacle["diameter"], obstacle["diameter"], np.zeros(len(b)),
                                            units="xy", offsets=b[:, :2], offset_transform=ax.transData,
                                            facecolors="0.35", linewidths=0, zorder=3))
        # the outline the solver laid (the bumps' envelope), whatever the shape: never recomputed here
        outline = obstacle["outline"]
        ax.add_patch(plt.Polygon(outline, closed=True, fill=False, edgecolor="black", linewidth=0.8, zorder=4))
        x_lo, x_hi = outline[:, 0].min(), outline[:, 0].max()
        y_lo, y_hi = outline[:, 1].min(), outline[:, 1].max()
        d_o, h_o, rotation = obstacle["diameter_o"], obstacle["h_o"], obstacle["rotation"]
        # d_o: the envelope's width across x (d_o itself for an unrotated shape), where it is widest (the
        # circle's centre, a triangle's horizontal side), label above the arrow
        ends = np.isclose(outline[:, 0], x_lo, atol=1e-6) | np.isclose(outline[:, 0], x_hi, atol=1e-6)
        y_arrow = float(np.mean(outline[ends, 1]))
        width = (f"$d_o = {d_o:g}\\,d$" if rotation == 0 else
                 f"${x_hi - x_lo:.3g}\\,d$ across ($d_o = {d_o:g}\\,d$, rotated {rotation:g}$^\\circ$)")
        dimension(x_lo, y_arrow, x_hi, y_arrow, width, 0.5 * (x_lo + x_hi), y_arrow + 0.22 * (x_hi - x_lo))
        # h_o: the gap between the outlet plane and the obstacle's lowest point, label beside it; with
        # h_o_reference = centre the scene's h_o is another height, and the gap is labelled as such
        gap = float(y_lo)
        x_low = float(np.mean(outline[np.isclose(outline[:, 1], y_lo, atol=1e-6), 0]))
        if gap > 0:
            text = f"$h_o = {h_o:g}\\,d$" if math.isclose(gap, h_o, abs_tol=1e-3) else f"gap ${gap:.3g}\\,d$"
            dimension(x_low, 0.0, x_low, gap, text, x_low + 0.5, gap / 2, ha="left")
        if obstacle["shape"] != "circle":
            title += f", {obstacle['shape'].replace('_', ' ')}"
        title += f", $h_o = {h_o:g}\\,d$"
    else:
        title += ", no obstacle"

    ax.set_xlim(-W / 2 - 2, W / 2 + 2)
    ax.set_ylim(exit_y - 1, y_max)
    ax.set_aspect("equal")
    ax.grid(False)
    ax.set_xlabel("$x/d$")
    ax.set_ylabel("$y/d$")
    ax.set_title(f"{title} (t = {snap['time']:.1f})", fontsize=9)
    plotstyle.save(fig, paths, dpi)
