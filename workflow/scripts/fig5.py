"""Fig. 5: (a) v_c/v_cn and (b) phi_c/phi_cn against h_o for every wall system."""
from analysis import plotstyle
from analysis.tables import read

runs = read(snakemake.input.runs)
systems = plotstyle.config_systems(snakemake)
fig, (a, b) = plotstyle.panel_pair()
for ax, column, label in ((a, "v_c_ratio", "$v_c/v_{cn}$"), (b, "phi_c_ratio", r"$\phi_c/\phi_{cn}$")):
    handles = plotstyle.versus_h_o(ax, runs, column, systems=systems)
    ax.axhline(1.0, color="black", linestyle=":", linewidth=1.0)
    ax.set_ylabel(label)
plotstyle.legend_below(fig, handles)
plotstyle.save(fig, snakemake.output, snakemake.params.dpi)
