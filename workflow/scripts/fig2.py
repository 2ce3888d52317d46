"""Fig. 2: (a) Q against h_o with the no-obstacle values, (b) Q/Q_n against h_o."""
from analysis import plotstyle
from analysis.tables import read

runs = read(snakemake.input.runs)
systems = plotstyle.config_systems(snakemake)
fig, (a, b) = plotstyle.panel_pair()
handles = plotstyle.versus_h_o(a, runs, "Q", reference="Q", systems=systems)
a.set_ylabel(r"$Q\ /\ \rho d^{3}\sqrt{g/d}$")
plotstyle.versus_h_o(b, runs, "Q_ratio", systems=systems)
b.axhline(1.0, color="black", linestyle=":", linewidth=1.0)
b.set_ylabel("$Q/Q_n$")
plotstyle.legend_below(fig, handles)
plotstyle.save(fig, snakemake.output, snakemake.params.dpi)
