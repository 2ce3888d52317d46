"""Fig. 1: the front view of the flowing silo from a full snapshot (analysis/front_view.py)."""
from analysis import plotstyle
from analysis.front_view import draw

draw(snakemake.input.snapshot, snakemake.params.options, plotstyle.config_systems(snakemake),  # noqa: F821
     snakemake.output, snakemake.params.dpi)  # noqa: F821
