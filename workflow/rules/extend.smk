# The budgeted extension (config claims.extend; analysis/extension.py; docs/statistics.md, "A budgeted
# extension"): after the base design (round 0), up to claims.extend.rounds rounds, each planned by a
# checkpoint from the claims decided so far, add fills to the runs whose tests are still open, until
# each claim resolves or the budget is spent. Round r's tests are decided at LOOK_LEVELS[r] (common.smk).
# Its fills, equilibrations, sets and coarse graining are simulate.smk's and analysis.smk's rules on
# further fill indices (analysis/sampling.py:extension_fills): nothing here simulates. Without rounds
# none of these rules is in the DAG.
#
#   snakemake -c2 results/<run>/extension/extension.md

wildcard_constraints:
    round="[0-9]+",


# Round r >= 1: the base design's per-set tables and those of the sets rounds 1..r added.
rule extension_tables:
    input:
        scalars=lambda wildcards: per_set(SET_SCALARS) + extension_sets(wildcards, [SET_SCALARS]),
        profiles=lambda wildcards: per_set(SET_PROFILE) + extension_sets(wildcards, [SET_PROFILE]),
        code=code("analysis/tables.py", "workflow/scripts/extension_tables.py"),
    output:
        sets=f"{ROUND_DIR}/sets.csv",
        profiles_sets=f"{ROUND_DIR}/profiles_sets.csv",
    wildcard_constraints:
        round="[1-9][0-9]*",
    log:
        f"{LOGS}/extension/round={{round}}/tables.log",
    benchmark:
        f"{BENCH}/extension/round={{round}}/tables.tsv"
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/extension_tables.py"


# The claims after round r: the tests decided before keep their verdicts, the open ones are one Holm
# family at LOOK_LEVELS[r].
rule extension_claims:
    input:
        unpack(round_claims_inputs),
        code=code("analysis/extension.py", "analysis/claims.py", "analysis/inference.py"),
    output:
        tests=f"{ROUND_DIR}/claims_tests.csv",
        verdicts=f"{ROUND_DIR}/claims.csv",
    log:
        f"{LOGS}/extension/round={{round}}/claims.log",
    benchmark:
        f"{BENCH}/extension/round={{round}}/claims.tsv"
    params:
        claims=lambda wildcards: {**{k: v for k, v in config["claims"].items() if k not in ("roles", "extend")},
                                  "alpha": LOOK_LEVELS[int(wildcards.round)]},
        roles=CLAIM_ROLES,
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/extension_claims.py"


# Which runs round r + 1 extends: a checkpoint, so that the DAG learns the round's fills and sets
# from it (analysis/extension.py:plan).
checkpoint extension_plan:
    input:
        tests=f"{ROUND_DIR}/claims_tests.csv",
        verdicts=f"{ROUND_DIR}/claims.csv",
        sets=lambda wildcards: round_tables(wildcards)["sets"],
        cost=f"{TABLES}/power_cost.csv",    # the base design's measured costs (statistics.smk)
        earlier=lambda wildcards: [PLAN.format(round=q) for q in range(int(wildcards.round))],
        code=code("analysis/extension.py", "analysis/power.py"),
    output:
        PLAN,
    log:
        f"{LOGS}/extension/round={{round}}/plan.log",
    benchmark:
        f"{BENCH}/extension/round={{round}}/plan.tsv"
    params:
        rounds=ROUNDS,
        per_round=int(EXT_CFG["fills_per_round"]),
        base_fills=len(FILLS),
        alpha=float(config["claims"]["alpha"]),
        power=float(config["claims"]["power"]),
        budget=float(EXT_CFG["budget_cpu_hours"]),
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/extension_plan.py"


# The verdicts after each round, the plans, and the sequential rule on synthetic data: REPORT.md's
# section "A budgeted extension".
rule extension_summary:
    input:
        # what each round's jobs took, beside what its plan priced
        unpack(lambda wildcards: {f"jobs_round_{r}": extension_job_benchmarks(r) for r in range(1, ROUNDS + 1)}),
        verdicts=[f"{EXT}/round={r}/claims.csv" for r in range(ROUNDS + 1)],
        plans=[PLAN.format(round=r) for r in range(ROUNDS)],
        code=code("analysis/extension.py", "analysis/costs.py"),
    output:
        rounds=f"{EXT}/rounds.csv",
        plans=f"{EXT}/plans.csv",
        calibration=f"{EXT}/calibration.csv",
        md=f"{EXT}/extension.md",
    log:
        f"{LOGS}/extension/summary.log",
    benchmark:
        f"{BENCH}/extension/summary.tsv"
    params:
        rounds=ROUNDS,
        base_fills=len(FILLS),
        per_round=int(EXT_CFG["fills_per_round"]),
        sets_per_fill=len(SETS) // len(FILLS),
        alpha=float(config["claims"]["alpha"]),
        trials=int(config["claims"]["calibration_trials"]),
        threads=int(config["solver"]["threads"]),
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/extension_summary.py"
