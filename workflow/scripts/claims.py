"""Snakemake script of rule claims: the paper's seven claims on the tidy tables (docs/tables.md;
analysis/claims.py):
  claims.csv        one row per claim: the systems in its roles, verdict, counts of the tests'
                    outcomes, a short reason
  claims_tests.csv  one row per elementary test, its numbers as numbers
  claims.md         the Markdown table of REPORT.md (numbers as text), after a line saying which
                    systems played the smooth and rough roles
input: sets, profiles_sets (the per-set values every test reads), independence (docs/tables.md):
each run's jackknife error is widened by the inflation factor of its run and quantity from
independence.csv (1 where the sets are independent).
params: claims (the config's criteria and family-wise alpha), roles ({role: system or None}, from
claims.roles), systems (the config's, for their labels)."""
from analysis.claims import Settings, evaluate, long_frame, markdown, roles_line, summary_frame
from analysis.tables import read

sm = snakemake  # noqa: F821
settings = Settings.from_config(sm.params.claims)
roles, systems = dict(sm.params.roles), dict(sm.params.systems)
# without an independence table (a rule that gives none): the plain errors, said so in the log
independence = read(sm.input.independence) if "independence" in sm.input.keys() else None
claims = evaluate(read(sm.input.sets), read(sm.input.profiles_sets), settings, roles=roles, independence=independence)
summary = summary_frame(claims, settings)
summary.to_csv(sm.output.csv, index=False)
long_frame(claims, settings).to_csv(sm.output.tests, index=False)
with open(sm.output.md, "w") as f:
    f.write(markdown(claims, settings, roles, systems))
with open(sm.log[0], "w") as f:
    f.write(roles_line(roles, systems) + "\n")
    f.write("error bars not widened: no independence table given\n" if independence is None else
            "error bars widened where independence.csv says so (factors: "
            + ", ".join(f"{r.walls} h_o={r.h_o_label} {r.quantity}: {r.inflation:.3f}"
                        for r in independence[independence.scope == "run"].itertuples() if r.inflation != 1)
            + ")\n")
    f.write(summary[["claim", "roles", "verdict", "tests", "tests_yes", "tests_no", "tests_unresolved"]]
            .to_string(index=False) + "\n")
