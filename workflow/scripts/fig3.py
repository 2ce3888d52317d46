"""Fig. 3: exit-plane vertical velocity against x/R, one panel per system of the config (its order)."""
from analysis import plotstyle
from analysis.tables import read

fig, axes = plotstyle.profile_panels(read(snakemake.input.profiles), "v_y", r"$v_y\ /\ \sqrt{gd}$",
                                     systems=plotstyle.config_systems(snakemake))
plotstyle.save(fig, snakemake.output, snakemake.params.dpi)
