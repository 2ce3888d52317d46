"""Fig. 4: exit-plane solid fraction against x/R, (a) smooth and (b) rough walls."""
from analysis import plotstyle
from analysis.tables import read

fig, axes = plotstyle.profile_panels(read(snakemake.input.profiles), "phi", r"solid fraction $\phi$")
plotstyle.save(fig, snakemake.output, snakemake.params.dpi)
