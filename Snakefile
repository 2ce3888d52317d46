# Reproduction of Sharma & Bhateja, "Impact of an obstacle on granular flow through apertures":
# from empty silos to every figure, the claims table and the report. See docs/pipeline.md.
import glob
import os
import sys

from snakemake.utils import min_version, validate

min_version("7.21")

REPO = os.path.dirname(workflow.main_snakefile)  # absolute, so that --directory elsewhere works

from analysis.config_check import ConfigError, check_config, load_yaml


def refuse(message):
    """Stop on a refused config with one line and exit status 1. Snakemake 7.21 prints an exception
    raised while the Snakefile is read with its class, file, line and a traceback line; from the
    command line we print the message alone (logger.error: the terminal and the run's log) and exit
    before any job. Called from Python (the snakemake() API), it raises instead."""
    if os.path.basename(sys.argv[0]) in ("snakemake", "__main__.py"):
        logger.error(str(message))
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(1)
    raise WorkflowError(str(message))


def refusing(check, *args):
    """check(*args), with a ConfigError turned into refuse()."""
    try:
        return check(*args)
    except ConfigError as e:
        refuse(e)


# The default config is read only when no --configfile is given: merging a user's config over the
# default would hide a key the user's file lacks, and the schema must see exactly what will run.
# (A --configfile is read by Snakemake itself before this file runs: docs/pipeline.md, "Refusals".)
if not workflow.overwrite_configfiles:
    _default_config = os.path.join(REPO, "config", "config.yaml")
    refusing(load_yaml, _default_config)   # a syntax error in one line, with its line and column
    workflow.configfile(_default_config)
validate(config, "workflow/schemas/config.schema.yaml")
# What the schema cannot say (analysis/config_check.py): NaN and infinities, h_o path labels,
# snapshot runs, the coarse-graining kernel against the exit region. One line naming the key.
refusing(check_config, config)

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

# Every scene the DAG builds, checked by the solver (silo check) before any job, when it is built;
# otherwise the check_scenes rule does it before the first simulation (workflow/rules/simulate.smk).
refusing(check_scenes_now)
