"""The power analysis of the claims (analysis/power.py, docs/statistics.md "Power analysis"):
  power.csv         one row per test of claims_tests.csv: the set-length factor k at which it is
                    expected to resolve with probability claims.power, the set length then, the runs it
                    involves, the config's CPU hours at that length
  power_claims.csv  one row per claim: the factor its verdict needs, its set length, CPU and wall hours;
                    with several fills also the fills per system its deciding tests need and their cost
  power_cost.csv    one row per system: CPU s per time unit of a sample set (from the sample jobs'
                    benchmark files), coarse graining per set, fill and equilibrate CPU s
input: tests (claims_tests.csv), claims (claims.csv), the benchmark files of the sample, coarse_grain,
fill and equilibrate jobs; params: power, systems ({walls: set_length, frames, runs, sets, fills}),
threads (a solver
job's threads: the cap of the CPU-time correction, analysis/costs.py)."""
from analysis.power import (FILL_PATH, RUN_PATH, SAMPLE_PATH, benchmark_frame, claim_frame, cost_frame,
                            power_frame)
from analysis.tables import read

p = snakemake.params
th = int(p.threads)
cost = cost_frame(benchmark_frame(snakemake.input.sample, SAMPLE_PATH, th), dict(p.systems),
                  coarse_grain=benchmark_frame(snakemake.input.coarse_grain, SAMPLE_PATH),
                  fill=benchmark_frame(snakemake.input.fill, FILL_PATH, th),
                  equilibrate=benchmark_frame(snakemake.input.equilibrate, RUN_PATH, th))
tests = power_frame(read(snakemake.input.tests), cost, float(p.power))
summary = read(snakemake.input.claims)
claims = claim_frame(tests, cost, verdicts=dict(zip(summary.claim.astype(int), summary.verdict)))
tests.to_csv(snakemake.output.tests, index=False)
claims.to_csv(snakemake.output.claims, index=False)
cost.to_csv(snakemake.output.cost, index=False)
with open(snakemake.log[0], "w") as log:
    log.write(cost.to_string(index=False) + "\n\n")
    log.write(claims[["claim", "verdict_now", "expected_verdict", "k", "set_length_needed", "cpu_hours",
                      "wall_hours"]].to_string(index=False) + "\n")
