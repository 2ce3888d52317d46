# Reproduction of Sharma & Bhateja, "Impact of an obstacle on granular flow through apertures":
# from empty silos to every figure, the claims table and the report. See docs/pipeline.md.
import os

from snakemake.utils import min_version, validate

min_version("7.21")

REPO = os.path.dirname(workflow.main_snakefile)  # absolute, so that --directory elsewhere works

# In dependency order: each file uses only what the files above it define.
include: "workflow/rules/config.smk"       # the default config, the schema and its defaults, refusals
include: "workflow/rules/common.smk"       # paths, run lists, the studies' scenes, resources, helpers
include: "workflow/rules/simulate.smk"     # build, scenes, fill, equilibrate, sample sets, snapshots
include: "workflow/rules/analysis.smk"     # coarse graining, tables
include: "workflow/rules/figures.smk"      # Figs. 1 to 5
include: "workflow/rules/validation.smk"   # LAMMPS cross-validation (variants of the simulate.smk stages)
include: "workflow/rules/accuracy.smk"     # what accuracy costs (variants of the simulate.smk stages)
include: "workflow/rules/report.smk"       # claims, REPORT.md, REPORT.html, VTU export
include: "workflow/rules/statistics.smk"   # power analysis: the set length each claim needs, its cost
include: "workflow/rules/extend.smk"       # the budgeted extension: rounds of more fills for the open claims
include: "workflow/rules/publish.smk"      # the reproduction copied into report.publish (docs/reproduction/)

report: "workflow/report/workflow.rst"


rule all:
    input:
        all_targets,
    default_target: True
    resources:
        **ANALYSIS_RESOURCES,


# Every scene the DAG builds, checked by the solver (silo check) before any job, when it is built;
# otherwise the check_scenes rule does it before the first simulation (workflow/rules/simulate.smk).
refusing(check_scenes_now)
# The solver's sources by content (analysis/solver_key.py): rewritten only when they change,
# so that the solver is rebuilt and the simulations run again in this invocation.
refresh_solver_key()
