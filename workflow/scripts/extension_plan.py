"""Snakemake script of checkpoint extension_plan: which runs the next round extends, the claims it pursues and
its price (analysis/extension.py:plan), as extension/round=<r>/plan.yaml."""
from analysis.extension import plan, read_plan, spent_before, write_plan
from analysis.tables import read

sm = snakemake  # noqa: F821
p = plan(read(sm.input.tests), read(sm.input.verdicts), read(sm.input.sets), read(sm.input.cost),
         round_=int(sm.wildcards.round), rounds=sm.params.rounds, per_round=sm.params.per_round,
         base_fills=sm.params.base_fills, alpha=sm.params.alpha, power=sm.params.power, budget=sm.params.budget,
         spent=spent_before([read_plan(x) for x in sm.input.earlier]))
write_plan(sm.output[0], p)
with open(sm.log[0], "w") as log:
    print(open(sm.output[0]).read(), file=log)
