# Statistics sized for the claims: for every test of the claims the set length at which it is expected
# to resolve (claims.power), and what the config's DAG costs then, from this run's own benchmark files
# (analysis/power.py; docs/statistics.md, "Power analysis").

rule power:
    input:
        tests=f"{TABLES}/claims_tests.csv",
        claims=f"{TABLES}/claims.csv",
        sample=per_set(BENCHMARK["sample"]),
        coarse_grain=per_set(BENCHMARK["coarse_grain"]),
        fill=per_fill(BENCHMARK["fill"]),
        equilibrate=per_run_fill(BENCHMARK["equilibrate"]),
        code=code("analysis/power.py", "analysis/costs.py"),
    output:
        tests=f"{TABLES}/power.csv",
        claims=f"{TABLES}/power_claims.csv",
        cost=f"{TABLES}/power_cost.csv",
    log:
        f"{LOGS}/power.log",
    benchmark:
        f"{BENCH}/power.tsv"
    params:
        power=config["claims"]["power"],
        systems={w: sample_design(w) for w in SYSTEMS},
        threads=config["solver"]["threads"],    # a solver job's: the cap of the CPU-time correction
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/power_table.py"


# Are consecutive sets independent? tau_int of Q(t), v_c(t), phi_c(t) over each run's consecutive sets
# against the set length, and the lag-1 correlation of consecutive set means pooled over the runs
# (analysis/independence.py; docs/statistics.md, "Independence of consecutive sets").
rule independence:
    input:
        series=f"{TABLES}/series.csv",
        sets=f"{TABLES}/sets.csv",
        code=code("analysis/independence.py", "analysis/coarse.py"),
    output:
        f"{TABLES}/independence.csv",
    log:
        f"{LOGS}/independence.log",
    benchmark:
        f"{BENCH}/independence.tsv"
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/independence_table.py"


# Are the claims' tests calibrated? Every kind of test on synthetic data with a known truth, built with
# this config's sets, fills and bins: wrong-verdict rates against their nominal level, and power
# (analysis/calibration.py; docs/statistics.md, "Calibration").
rule calibration:
    input:
        code=code("analysis/calibration.py", "analysis/inference.py", "analysis/claims.py", "analysis/stats.py"),
    output:
        f"{TABLES}/calibration.csv",
    log:
        f"{LOGS}/calibration.log",
    benchmark:
        f"{BENCH}/calibration.tsv"
    params:
        sets=config["sampling"]["sets"],
        fills=config["sampling"]["fills"],
        bins=len(bin_centres(config["scene"]["silo"]["aperture"], config["coarse_graining"]["spacing"],
                             config["coarse_graining"]["x_range"])),
        tolerance=config["claims"]["tolerance"],
        trials=config["claims"]["calibration_trials"],
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/calibration_table.py"
