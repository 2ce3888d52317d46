"""Combine the sample sets of every run into tidy tables: mean and standard error of the mean (over the
fills' means where a run has several), and the fill-to-fill share of each run's variance. A set
left out of its run's means (no v_c: no grain in the central bin) is named on stderr; n_sets counts
the sets each run's means are over (analysis/tables.py:combine_runs)."""
import sys

import pandas as pd

from analysis.tables import RUN_KEYS, combine_profiles, combine_runs, fill_table, incomplete_sets, read

sets = pd.concat(map(read, snakemake.input.scalars), ignore_index=True).sort_values(RUN_KEYS + ["set"])
profiles_sets = pd.concat(map(read, snakemake.input.profiles), ignore_index=True)

for line in incomplete_sets(sets):
    print(f"combine_sets: {line}", file=sys.stderr)
sets.to_csv(snakemake.output.sets, index=False)
profiles_sets.to_csv(snakemake.output.profiles_sets, index=False)
combine_runs(sets).to_csv(snakemake.output.runs, index=False)
combine_profiles(profiles_sets).to_csv(snakemake.output.profiles, index=False)
fill_table(sets).to_csv(snakemake.output.fills, index=False)
