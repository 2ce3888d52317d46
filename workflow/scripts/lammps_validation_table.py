"""Snakemake script of rule validation_table: our solver against LAMMPS, one CSV (docs/lammps.md;
analysis/lammps/compare.py:validation_table)."""
import os

from analysis.lammps.compare import validation_table

sm = snakemake  # noqa: F821
with open(sm.log[0], "w") as log:
    validation_table(sm.output[0], os.path.dirname(sm.output[0]), sm.params.runs, sm.params.sets, sm.params.cg,
                     sm.params.nsigma, sm.params.lmp is not None, log)
