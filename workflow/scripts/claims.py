"""Evaluate the paper's seven claims on the tidy tables (docs/tables.md):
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
from analysis.claims import CLAIM_ROLES, Settings, evaluate, long_frame, summary_frame, to_frame
from analysis.config_check import ROLES
from analysis.tables import read

settings = Settings.from_config(snakemake.params.claims)
roles = dict(snakemake.params.roles)
systems = dict(snakemake.params.systems)
# without an independence table (a rule that gives none): the plain errors, said so in the log
independence = read(snakemake.input.independence) if "independence" in snakemake.input.keys() else None
claims = evaluate(read(snakemake.input.sets), read(snakemake.input.profiles_sets), settings, roles=roles,
                  independence=independence)
summary = summary_frame(claims, settings)
summary.to_csv(snakemake.output.csv, index=False)
long_frame(claims, settings).to_csv(snakemake.output.tests, index=False)


def cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def played_by(role):
    name = roles.get(role)
    if name is None:
        needing = [str(n) for n, r in CLAIM_ROLES.items() if role in r]
        return (f"the {role} role: no system of the config (`claims.roles.{role}`), so claims "
                f"{', '.join(needing)} are not resolved")
    s = systems.get(name) or {}
    label = f", {s['label']}" if s.get("label") else ""
    return (f"the {role} role: system `{name}` ({s.get('count', '?')} grains{label}, front/rear friction "
            f"{s.get('front', float('nan')):g} / {s.get('rear', float('nan')):g})")


others = [n for n in systems if n not in roles.values()]
roles_line = ("Roles of the systems in the claims (config `claims.roles`): "
              + "; ".join(played_by(r) for r in ROLES) + "."
              + (f" Not in the claims: {', '.join(f'`{n}`' for n in others)}." if others else ""))
table = to_frame(claims, settings)
lines = [roles_line, "", "| # | claim | criterion | numbers (each test: its estimate [interval at its Holm level]) | verdict |",
         "| --- | --- | --- | --- | --- |"]
lines += [f"| {r.claim} | {cell(r.statement)} | {cell(r.criterion)} | {cell(r.numbers)} | **{r.verdict}** |"
          for r in table.itertuples()]
with open(snakemake.output.md, "w") as f:
    f.write("\n".join(lines) + "\n")
with open(snakemake.log[0], "w") as f:
    f.write(roles_line + "\n")
    f.write("error bars not widened: no independence table given\n" if independence is None else
            "error bars widened where independence.csv says so (factors: "
            + ", ".join(f"{r.walls} h_o={r.h_o_label} {r.quantity}: {r.inflation:.3f}"
                        for r in independence[independence.scope == "run"].itertuples() if r.inflation != 1)
            + ")\n")
    counts = summary[["claim", "roles", "verdict", "tests", "tests_yes", "tests_no", "tests_unresolved"]]
    f.write(counts.to_string(index=False) + "\n")
