"""Snakemake script of rule report_md: results/<run>/REPORT.md (analysis/report.py)."""
from analysis.report import write

sm = snakemake  # noqa: F821
write(sm.output[0], dict(sm.input.items()), sm.params.config, sm.params.roles, sm.params.validation,
      sm.params.accuracy)
