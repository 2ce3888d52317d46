"""Export a snapshot run to VTU files (one per frame) and a .pvd collection for ParaView."""
import sys

from analysis.h5md import SampleSetError
from analysis.vtu import export_set

try:
    files = export_set(snakemake.input.snapshot, snakemake.output[0], snakemake.params.contact_network)
except SampleSetError as e:   # one line, not a traceback; Snakemake removes the partial folder
    sys.exit(str(e))
with open(snakemake.log[0], "w") as f:
    f.write("\n".join(str(p) for p in files) + "\n")
