"""Fig. 3: exit-plane vertical velocity against x/R, (a) smooth and (b) rough walls."""
from analysis import plotstyle
from analysis.tables import read

fig, axes = plotstyle.profile_panels(read(snakemake.input.profiles), "v_y", r"$v_y\ /\ \sqrt{gd}$")
plotstyle.save(fig, snakemake.output, snakemake.params.dpi)
