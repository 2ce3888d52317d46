"""Fig. 1: front view of the flowing silo from a full snapshot, grains coloured by speed, the obstacle
and the geometry (W, D, d_o, h_o, the re-entry line y = exit_y) drawn."""
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import EllipseCollection

from analysis import plotstyle
from analysis.h5md import SampleSet

s = SampleSet(snakemake.input.snapshot)
p = s.parameters
snap = s.snapshot(-1)
opts = snakemake.params.options
W, D, exit_y = float(p["width"]), float(p["aperture"]), float(p["exit_y"])
y_max = float(opts.get("y_max", 60.0))

pos, d = snap["position"], snap["diameter"]
speed = np.linalg.norm(snap["velocity"], axis=1)
shown = (pos[:, 1] >= exit_y - 1) & (pos[:, 1] <= y_max + 1)

plotstyle.apply()
fig, ax = plt.subplots(figsize=(4.2, 4.2 * (y_max - exit_y + 4) / (W + 8)), constrained_layout=True)
grains = EllipseCollection(d[shown], d[shown], np.zeros(shown.sum()), units="xy",
                           offsets=pos[shown, :2], offset_transform=ax.transData,
                           array=speed[shown], cmap="viridis", linewidths=0)
ax.add_collection(grains)
fig.colorbar(grains, ax=ax, shrink=0.6, label=r"speed $|v|\ /\ \sqrt{gd}$")

obstacle = s.obstacle()
if obstacle is not None:
    b = obstacle["position"]
    ax.add_collection(EllipseCollection(obstacle["diameter"], obstacle["diameter"], np.zeros(len(b)),
                                        units="xy", offsets=b[:, :2], offset_transform=ax.transData,
                                        facecolors="0.35", linewidths=0))
    ax.add_patch(plt.Circle((0.0, obstacle["centre_y"]), obstacle["envelope_diameter"] / 2, fill=False,
                            edgecolor="black", linewidth=0.8))
    h_o = float(p["obstacle_h_o"])
    # h_o is the gap between the outlet plane and the obstacle's lowest point; drawn over the grains
    ax.annotate("", xy=(0, 0), xytext=(0, h_o), zorder=5,
                arrowprops={"arrowstyle": "<->", "lw": 1.0, "color": "white"})
    ax.text(0.4, h_o / 2, "$h_o$", va="center", fontsize=8, zorder=5,
            bbox={"facecolor": "white", "edgecolor": "none", "pad": 0.5, "alpha": 0.8})

# walls: sides, base either side of the aperture, and the re-entry line
wall = {"color": "black", "linewidth": 1.5}
ax.plot([-W / 2, -W / 2], [0, y_max], **wall)
ax.plot([W / 2, W / 2], [0, y_max], **wall)
ax.plot([-W / 2, -D / 2], [0, 0], **wall)
ax.plot([D / 2, W / 2], [0, 0], **wall)
ax.axhline(exit_y, color="0.5", linestyle=":", linewidth=0.8)
ax.text(-W / 2, exit_y + 0.4, "re-entry at the top", fontsize=7, color="0.4")
ax.annotate("", xy=(-D / 2, 0.0), xytext=(-D / 2 - 4, -2.5), arrowprops={"arrowstyle": "->", "lw": 0.6})
ax.annotate("", xy=(D / 2, 0.0), xytext=(D / 2 + 4, -2.5), arrowprops={"arrowstyle": "->", "lw": 0.6})
ax.text(D / 2 + 4.2, -3.0, f"aperture $D = {D:g}\,d$", fontsize=7)
ax.set_xlim(-W / 2 - 2, W / 2 + 2)
ax.set_ylim(exit_y - 1, y_max)
ax.set_aspect("equal")
ax.grid(False)
ax.set_xlabel("$x/d$")
ax.set_ylabel("$y/d$")
ax.set_title(f"{p.get('scene_name', '')}, t = {snap['time']:.1f}", fontsize=8)
plotstyle.save(fig, snakemake.output, snakemake.params.dpi)
