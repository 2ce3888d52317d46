# Coarse graining of each sample set at the exit plane (its rows carry the set's fill), then the
# statistics over the sets. Each set
# also writes its per-frame series (time, outflow mass, Q, the central bin's v_c and phi_c, whose frame
# average is the set's value: analysis/coarse.py), for the independence check (statistics.smk).

rule coarse_grain:
    input:
        frames=SET_FRAMES,
        code=code("workflow/scripts/coarse_grain.py", "analysis/coarse.py", "analysis/h5md.py"),
    output:
        profile=SET_PROFILE,
        scalars=SET_SCALARS,
        series=SET_SERIES,
    log:
        f"{LOGS}/coarse_grain/{RUN_DIR}/set={{k}}.log",
    benchmark:
        BENCHMARK["coarse_grain"]
    params:
        cg=" ".join(f"--{k.replace('_', '-')} {v}" for k, v in config["coarse_graining"].items()),
        fill=fill_index,
    resources:
        **analysis_resources(FRAMES),
    shell:
        "$SILO_PYTHON {input.code[0]} {input.frames} {output.profile} {output.scalars} --series {output.series}"
        " --walls {wildcards.system}"
        " --h-o {wildcards.h_o} --set {wildcards.k} --fill {params.fill} {params.cg} > {log} 2>&1"


# Tidy tables (one observation per row) that the figures and claims read: a figure never touches the
# raw frames, so restyling it redoes only that figure.
rule combine_sets:
    input:
        profiles=per_set(SET_PROFILE),
        scalars=per_set(SET_SCALARS),
        code=code("analysis/tables.py", "analysis/stats.py"),
    output:
        sets=f"{TABLES}/sets.csv",
        profiles_sets=f"{TABLES}/profiles_sets.csv",
        runs=report(f"{TABLES}/runs.csv", caption="../report/runs.rst", category="Tables"),
        profiles=report(f"{TABLES}/profiles.csv", caption="../report/profiles.rst", category="Tables"),
        fills=f"{TABLES}/fills.csv",
    log:
        f"{LOGS}/combine_sets.log",
    benchmark:
        BENCHMARK["combine_sets"]
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/combine_sets.py"


# The sets' per-frame series in one tidy table (one row per run, set and frame), for the independence check.
rule combine_series:
    input:
        series=per_set(SET_SERIES),
        code=code("workflow/scripts/combine_series.py"),
    output:
        f"{TABLES}/series.csv",
    log:
        f"{LOGS}/combine_series.log",
    benchmark:
        f"{BENCH}/combine_series.tsv"
    resources:
        **ANALYSIS_RESOURCES,
    shell:
        "$SILO_PYTHON {input.code[0]} {output} {input.series} > {log} 2>&1"
