# Reproduction of Sharma & Bhateja, "Impact of an obstacle on granular flow through apertures":
# from empty silos to every figure, the claims table and the report. See docs/pipeline.md.
import glob
import os

from snakemake.utils import min_version, validate

min_version("7.21")

REPO = os.path.dirname(workflow.main_snakefile)  # absolute, so that --directory elsewhere works

# The default config is read only when no --configfile is given: merging a user's config over the
# default would hide a key the user's file lacks, and the schema must see exactly what will run.
if not workflow.overwrite_configfiles:
    workflow.configfile(os.path.join(REPO, "config", "config.yaml"))
validate(config, "workflow/schemas/config.schema.yaml")

report: "workflow/report/workflow.rst"

# common.smk defines the paths and helpers every other rule file uses, so it comes first.
include: "workflow/rules/common.smk"


rule all:
    input:
        all_targets,
    default_target: True


for _rules in sorted(glob.glob(os.path.join(REPO, "workflow", "rules", "*.smk"))):
    if os.path.basename(_rules) != "common.smk":
        include: _rules
