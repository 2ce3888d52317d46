"""Snakemake script of rule extension_claims: the claims after one round of the extension, the tests decided
at earlier rounds keeping their verdicts, the open ones one Holm family at this round's level
(analysis/extension.py):
  claims_tests.csv  every test (claims.long_frame) with the round that decided it
  claims.csv        each claim's verdict after this round"""
from analysis.claims import Settings, evaluate, long_frame
from analysis.extension import decided_tests, sequential_frame, verdict_frame
from analysis.tables import read

sm = snakemake  # noqa: F821
round_ = int(sm.wildcards.round)
settings = Settings.from_config(sm.params.claims)
decided = decided_tests(read(sm.input.previous), round_ - 1) if "previous" in sm.input.keys() else None
claims = evaluate(read(sm.input.sets), read(sm.input.profiles_sets), settings, roles=dict(sm.params.roles),
                  decided=decided)
sequential_frame(long_frame(claims, settings), claims, round_).to_csv(sm.output.tests, index=False)
verdicts = verdict_frame(claims, round_, settings.alpha)
verdicts.to_csv(sm.output.verdicts, index=False)
with open(sm.log[0], "w") as log:
    print(f"round {round_}, alpha {settings.alpha:g}, {len(decided or {})} tests decided before", file=log)
    print(verdicts.to_string(index=False), file=log)
