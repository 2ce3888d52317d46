"""The stage_costs rule (workflow/rules/report.smk): tables/costs.csv, the measured time of each stage
from its jobs' benchmark files (analysis/costs.py). The build is priced only where this pipeline ran it."""
from pathlib import Path

from analysis.costs import stage_costs

files = {k: [v] for k, v in snakemake.params.optional.items() if Path(v).exists()}
files.update({stage: snakemake.input[f"bench_{stage}"] for stage in snakemake.params.stages})
costs = stage_costs(files)
costs.to_csv(snakemake.output[0], index=False)
Path(snakemake.log[0]).write_text(costs.to_string() + "\n")
