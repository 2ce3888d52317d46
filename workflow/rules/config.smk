# The config, before anything else: the default file (only without --configfile), the schema with its
# defaults, and what the schema cannot say. The Snakefile includes this file first; it has no rules.
import os
import sys

from snakemake.common import Mode

from analysis.config_check import ConfigError, check_changed_keys, check_config, check_schema, load_config_file
from analysis.results_binding import check_bound, replace_flag, write_bound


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
    refusing(load_config_file, _default_config)   # a syntax error (line, column) or an empty file: one line
    workflow.configfile(_default_config)
# The file(s) the config came from, for the schema's one-line refusals (a --config KEY=VALUE is over them).
CONFIG_SOURCE = ", ".join(os.path.relpath(f, REPO) if os.path.abspath(f).startswith(REPO + os.sep) else f
                          for f in workflow.overwrite_configfiles or [_default_config])

# `--config replace=true`: replace the results a different config made under the same run: (below);
# taken out before the schema, and never part of the run's config.
REPLACE_RESULTS = refusing(replace_flag, config.pop("replace", False))

# The optional sections the user's config gives itself: validation and accuracy_cost add their
# scenes to the solver's check when given or in the default target (study_on in common.smk),
# whereas check_schema() below fills every optional section in from the schema's defaults.
USER_SECTIONS = frozenset(name for name in ("validation", "accuracy_cost") if name in config)
# The claims' roles the user's config names itself: each must be one of its systems, while a default
# role (the system of the role's name) that the config lacks leaves the claims that need it unresolved.
_claims = config.get("claims")
USER_ROLES = frozenset(_claims["roles"]) if isinstance(_claims, dict) and isinstance(_claims.get("roles"), dict) else frozenset()
# A key whose meaning changed (scene.walls -> scene.surfaces, issue 8): named, with what to write instead,
# before the schema (which would only call it unexpected).
refusing(check_changed_keys, config)
# The schema, its defaults filled in (as snakemake.utils.validate does), a violation in one line naming
# the key path and what is expected: `config/x.yaml: sampling.sets: expected an integer >= 2, got 'ten'`.
refusing(check_schema, config, CONFIG_SOURCE)
# What the schema cannot say (analysis/config_check.py): NaN and infinities, h_o path labels,
# snapshot runs, systems' scene overrides, the claims' roles, the author, the coarse-graining kernel
# against the exit region of every system. One line naming the key.
refusing(check_config, config, USER_ROLES)

# One run, one config (analysis/results_binding.py, docs/pipeline.md): a config whose keys that change
# results differ from those results/<run>/config.yaml records is refused before any job, also in a dry
# run, naming the keys, unless --config replace=true. Checked by the main Snakemake only (not a job's
# own, nor --lint, which reads the rules alone).
if workflow.mode == Mode.default and "--lint" not in sys.argv:
    BINDING = refusing(check_bound, f"results/{config['run']}", config, REPLACE_RESULTS)


onstart:
    # Jobs are about to run (no dry run, --report, --list...): the results, logs and benchmarks folders
    # must take a file (a read-only or full one refused here, before any job, so none is left
    # incomplete), then the config is recorded. Snakemake holds its lock here: release it first.
    try:
        write_bound(RES, config, (LOGS, BENCH))
    except ConfigError as e:
        workflow.persistence.unlock()
        refuse(e)
