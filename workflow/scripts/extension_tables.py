"""Snakemake script of rule extension_tables: a round's per-set tables, the base design's sets and those the
extension's rounds added so far (analysis/extension.py)."""
import pandas as pd

from analysis.tables import RUN_KEYS, read

sm = snakemake  # noqa: F821
sets = pd.concat(map(read, sm.input.scalars), ignore_index=True).sort_values(RUN_KEYS + ["set"])
sets.to_csv(sm.output.sets, index=False)
pd.concat(map(read, sm.input.profiles), ignore_index=True).to_csv(sm.output.profiles_sets, index=False)
with open(sm.log[0], "w") as log:
    print(sets.groupby(RUN_KEYS)["fill"].nunique().rename("fills").to_string(), file=log)
