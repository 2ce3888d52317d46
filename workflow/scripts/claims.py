"""Evaluate the paper's seven claims on the tidy tables (docs/tables.md):
  claims.csv        one row per claim: the systems in its roles, verdict, counts of the tests'
                    outcomes, a short reason
  claims_tests.csv  one row per elementary test, its numbers as numbers
  claims.md         the Markdown table of REPORT.md (numbers as text), after a line saying which
                    systems played the smooth and rough roles
input: runs, profiles, profiles_sets, independence (docs/tables.md): every error bar of a run is
widened by the inflation factor of its run and quantity from independence.csv before the tests
(analysis.independence.widen; 1 where the sets are independent).
params: claims (the config's thresholds), roles ({role: system or None}, from claims.roles),
systems (the config's, for their labels)."""
from analysis.claims import CLAIM_ROLES, Settings, evaluate, long_frame, summary_frame, to_frame
from analysis.config_check import ROLES
from analysis.independence import widen
from analysis.tables import read

settings = Settings(**snakemake.params.claims)
roles = dict(snakemake.params.roles)
systems = dict(snakemake.params.systems)
# per-set profiles: claim 5's paired symmetry test (without them, the unpaired test, said so in its note)
profiles_sets = read(snakemake.input.profiles_sets) if "profiles_sets" in snakemake.input.keys() else None
runs, profiles = read(snakemake.input.runs), read(snakemake.input.profiles)
# error bars widened per run and quantity where consecutive sets are correlated (factor 1 elsewhere);
# without an independence table (a rule that gives none): the plain errors, said so in the log
factors = None
if "independence" in snakemake.input.keys():
    runs, profiles, factors = widen(runs, profiles, read(snakemake.input.independence))
claims = evaluate(runs, profiles, settings, roles=roles, profiles_sets=profiles_sets)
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
lines = [roles_line, "", "| # | claim | criterion | numbers (mean ± sem over sets) | verdict |",
         "| --- | --- | --- | --- | --- |"]
lines += [f"| {r.claim} | {cell(r.statement)} | {cell(r.criterion)} | {cell(r.numbers)} | **{r.verdict}** |"
          for r in table.itertuples()]
with open(snakemake.output.md, "w") as f:
    f.write("\n".join(lines) + "\n")
with open(snakemake.log[0], "w") as f:
    f.write(roles_line + "\n")
    f.write("error bars not widened: no independence table given\n" if factors is None else
            "error bars widened (factor per run and quantity): "
            + ", ".join(f"{w} h_o={h} {q}: {x:.3f}" for (w, h, q), x in factors.items()) + "\n")
    counts = summary[["claim", "roles", "verdict", "tests", "tests_yes", "tests_no", "tests_unresolved"]]
    f.write(counts.to_string(index=False) + "\n")
