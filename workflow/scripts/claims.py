"""Evaluate the paper's seven claims on the tidy tables (docs/tables.md):
  claims.csv        one row per claim: verdict, counts of the tests' outcomes, a short reason
  claims_tests.csv  one row per elementary test, its numbers as numbers
  claims.md         the Markdown table of REPORT.md (numbers as text)
claims_tests.csv goes where the rule's output `tests` says; a rule without that output gets it beside
claims.csv (the log says so)."""
from pathlib import Path

from analysis.claims import Settings, evaluate, long_frame, summary_frame, to_frame
from analysis.tables import read

settings = Settings(**snakemake.params.claims)
claims = evaluate(read(snakemake.input.runs), read(snakemake.input.profiles), settings)
summary = summary_frame(claims, settings)
summary.to_csv(snakemake.output.csv, index=False)
tests_path = snakemake.output.get("tests") or str(Path(snakemake.output.csv).with_name("claims_tests.csv"))
long_frame(claims, settings).to_csv(tests_path, index=False)


def cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


table = to_frame(claims, settings)
lines = ["| # | claim | criterion | numbers (mean ± sem over sets) | verdict |", "| --- | --- | --- | --- | --- |"]
lines += [f"| {r.claim} | {cell(r.statement)} | {cell(r.criterion)} | {cell(r.numbers)} | **{r.verdict}** |"
          for r in table.itertuples()]
with open(snakemake.output.md, "w") as f:
    f.write("\n".join(lines) + "\n")
with open(snakemake.log[0], "w") as f:
    counts = summary[["claim", "verdict", "tests", "tests_yes", "tests_no", "tests_unresolved"]]
    f.write(counts.to_string(index=False) + "\n")
    if not snakemake.output.get("tests"):
        f.write(f"{tests_path}: not an output of the rule (declare `tests=` in rule claims to track it)\n")
