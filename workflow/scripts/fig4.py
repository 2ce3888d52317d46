"""Fig. 4: exit-plane solid fraction against x/R, one panel per system of the config (its order)."""
from analysis import plotstyle
from analysis.tables import read

fig, axes = plotstyle.profile_panels(read(snakemake.input.profiles), "phi", r"solid fraction $\phi$",
                                     systems=plotstyle.config_systems(snakemake))
plotstyle.save(fig, snakemake.output, snakemake.params.dpi)
