"""Snakemake script of rule extension_summary: the verdicts after each round (rounds.csv), the plans
(plans.csv), the sequential rule on synthetic data (calibration.csv) and REPORT.md's section
(extension.md; analysis/extension.py)."""
import os

import pandas as pd

from analysis.costs import benchmark_cpu_seconds
from analysis.extension import calibration_frame, markdown, plans_frame, read_plan
from analysis.tables import read

sm = snakemake  # noqa: F821
rounds = [read(p) for p in sm.input.verdicts]
plans = [read_plan(p) for p in sm.input.plans]
# plan r started round r + 1: the CPU hours of that round's jobs (none where it extended nothing)
jobs = dict(sm.input.items())
measured = [benchmark_cpu_seconds(jobs.get(f"jobs_round_{p['round'] + 1}", []), sm.params.threads) / 3600.0
            for p in plans]
pd.concat(rounds, ignore_index=True).to_csv(sm.output.rounds, index=False)
plans_frame(plans, measured).to_csv(sm.output.plans, index=False)
cal = calibration_frame(sm.params.rounds, sm.params.base_fills, sm.params.per_round, sm.params.sets_per_fill,
                        sm.params.alpha, sm.params.trials)
cal.to_csv(sm.output.calibration, index=False)
res = os.path.dirname(os.path.dirname(sm.output.md))
paths = {k: os.path.relpath(sm.output[k], res) for k in ("rounds", "plans", "calibration")}
with open(sm.output.md, "w") as fh:
    fh.write(markdown(rounds, plans, cal, paths, measured))
with open(sm.log[0], "w") as log:
    print(cal.to_string(index=False), file=log)
