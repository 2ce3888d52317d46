"""tables/independence.csv: are a run's consecutive sample sets independent? (analysis/independence.py)"""
from analysis.independence import QUANTITIES, independence_table, markdown_section, verdict
from analysis.tables import read

table = independence_table(read(snakemake.input.series), read(snakemake.input.sets))
table.to_csv(snakemake.output[0], index=False)
with open(snakemake.log[0], "w") as f:
    print(table.to_string(), file=f)
    print(f"\nverdict: {'correlated' if verdict(table) else 'independent'} "
          f"({', '.join(q for q in QUANTITIES if table[(table.scope == 'pooled') & (table.quantity == q)].correlated.any())})",
          file=f)
    print("\n" + markdown_section(table), file=f)
