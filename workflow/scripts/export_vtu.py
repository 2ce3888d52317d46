"""Export a snapshot run to VTU files (one per frame) and a .pvd collection for ParaView."""
from analysis.vtu import export_set

files = export_set(snakemake.input.snapshot, snakemake.output[0])
with open(snakemake.log[0], "w") as f:
    f.write("\n".join(str(p) for p in files) + "\n")
