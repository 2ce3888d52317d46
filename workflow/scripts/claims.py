"""Evaluate the paper's seven claims on the tidy tables: CSV and a Markdown table for the report."""
from analysis.claims import Settings, evaluate, to_frame
from analysis.tables import read

settings = Settings(**snakemake.params.claims)
claims = to_frame(evaluate(read(snakemake.input.runs), read(snakemake.input.profiles), settings), settings)
claims.to_csv(snakemake.output.csv, index=False)


def cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


lines = ["| # | claim | criterion | numbers (mean ± sem over sets) | verdict |", "| --- | --- | --- | --- | --- |"]
lines += [f"| {r.claim} | {cell(r.statement)} | {cell(r.criterion)} | {cell(r.numbers)} | **{r.verdict}** |"
          for r in claims.itertuples()]
with open(snakemake.output.md, "w") as f:
    f.write("\n".join(lines) + "\n")
with open(snakemake.log[0], "w") as f:
    f.write(claims[["claim", "verdict"]].to_string(index=False) + "\n")
