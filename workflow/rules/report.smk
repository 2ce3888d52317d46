# Claims table, REPORT.md (the page a person reads first), REPORT.html (the same page with its
# figures inside, for a browser, offline) and the VTU export of the snapshot runs.

localrules: report_html

rule claims:
    input:
        sets=f"{TABLES}/sets.csv",                     # every test reads the per-set values
        profiles_sets=f"{TABLES}/profiles_sets.csv",
        independence=f"{TABLES}/independence.csv",     # error bars widened where sets are correlated
        code=code("analysis/claims.py", "analysis/inference.py", "analysis/stats.py", "analysis/tables.py",
                  "analysis/independence.py"),
    output:
        csv=report(f"{TABLES}/claims.csv", caption="../report/claims.rst", category="Claims"),
        tests=f"{TABLES}/claims_tests.csv",
        md=f"{TABLES}/claims.md",
    log:
        f"{LOGS}/claims.log",
    params:
        # the criteria and alpha (Settings.from_config takes its own keys; power, n_sigma,
        # calibration_trials and extend are other rules'); with an extension, round 0's share of alpha
        claims={**{k: v for k, v in config["claims"].items() if k not in ("roles", "extend")},
                "alpha": LOOK_LEVELS[0]},
        roles=CLAIM_ROLES,          # role -> the system that plays it (None: none does)
        systems=config["systems"],
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/claims.py"


# Claim 3 at every placement (config report.claim3_study; config/claim3.yaml): the smooth role's deficit
# at each h_o and the study's own tests; the LAMMPS route's deficits where validation: ran them.
rule claim3_study:
    input:
        sets=f"{TABLES}/sets.csv",
        profiles_sets=f"{TABLES}/profiles_sets.csv",
        **({"validation": f"{VAL}/lammps.csv"} if config["report"]["validation"] else {}),
        code=code("analysis/claim3_study.py", "analysis/claims.py", "analysis/inference.py"),
    output:
        deficits=f"{TABLES}/claim3.csv",
        tests=f"{TABLES}/claim3_tests.csv",
        engines=f"{TABLES}/claim3_engines.csv",
        md=f"{TABLES}/claim3.md",
    log:
        f"{LOGS}/claim3_study.log",
    benchmark:
        f"{BENCH}/claim3_study.tsv"
    params:
        claims={k: v for k, v in config["claims"].items() if k != "roles"},
        smooth=CLAIM_ROLES["smooth"],
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/claim3_study.py"


# The measured time of each stage (analysis/costs.py), from every priced job's benchmark file. The
# build is priced only when this pipeline ran it: requiring its benchmark would force a rebuild.
rule stage_costs:
    input:
        unpack(lambda wildcards: {f"bench_{k}": v for k, v in stage_benchmarks().items()}),
        code=code("analysis/costs.py", "workflow/scripts/stage_costs.py"),
    output:
        f"{TABLES}/costs.csv",
    log:
        f"{LOGS}/stage_costs.log",
    benchmark:
        f"{BENCH}/stage_costs.tsv"
    params:
        stages=list(stage_benchmarks()),
        optional={"build_solver": BENCHMARK["build_solver"]},
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/stage_costs.py"


rule report_md:
    input:
        unpack(report_sections),
        costs=f"{TABLES}/costs.csv",
        script=code("workflow/scripts/report_md.py")[0],
        report_code=code("analysis/report.py"),
        runs=f"{TABLES}/runs.csv",
        sets=f"{TABLES}/sets.csv",
        claims=f"{TABLES}/claims.md",
        claims_tests=f"{TABLES}/claims_tests.csv",   # the symmetry finding (analysis/symmetry.py)
        claims_csv=f"{TABLES}/claims.csv",           # beside the previous rule's verdicts
        previous_rule=code("workflow/report/previous_rule.csv")[0],
        calibration=f"{TABLES}/calibration.csv",     # are the tests calibrated? (statistics.smk)
        calibration_code=code("analysis/calibration.py"),
        # its bumps' numbers: those the solver laid, in the first sample set of the first system at the
        # config's first h_o (H_O holds only the obstacle placements; none: no set, the line says so)
        obstacle_set=[SET_FRAMES.format(system=SYSTEMS[0], h_o=H_O[0], k=SETS[0])] if H_O else [],
        profiles_sets=f"{TABLES}/profiles_sets.csv",
        profiles=f"{TABLES}/profiles.csv",
        symmetry_code=code("analysis/symmetry.py", "analysis/h5md.py"),
        power=f"{TABLES}/power.csv",            # statistics sized for the claims (statistics.smk)
        power_claims=f"{TABLES}/power_claims.csv",
        power_cost=f"{TABLES}/power_cost.csv",
        power_code=code("analysis/power.py"),
        steadiness=f"{TABLES}/steadiness.csv",       # the transient against the equilibration (figures.smk)
        steadiness_png=f"{FIGURES}/steadiness.png",
        steadiness_code=code("analysis/steadiness.py"),
        independence=f"{TABLES}/independence.csv",   # are consecutive sets independent? (statistics.smk)
        independence_code=code("analysis/independence.py"),
        fills=f"{TABLES}/fills.csv",                 # the fill-to-fill share (analysis.smk)
        figures=[f"{FIGURES}/{f}.png" for f in FIGURE_NAMES],
        captions=code(*(FIGURE_REGISTRY[f].caption for f in FIGURE_NAMES)),
        registry=code("workflow/report/figures.yaml")[0],   # what the paper's figures show
        paper_code=code("analysis/paper.py"),
    output:
        f"{RES}/REPORT.md",
    log:
        f"{LOGS}/report_md.log",
    params:
        config=config,
        validation=VAL_CFG,
        accuracy=ACC_CFG,
        roles=CLAIM_ROLES,
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/logged.py"


# REPORT.md as one HTML file with its figures embedded (pandoc, Debian's package; analysis/report.py
# write_html): it works offline, moved or mailed; the links to files beside REPORT.md become their names.
# `snakemake --report` makes Snakemake's own report, which downloads its scripts.
rule report_html:
    input:
        unpack(report_sections),
        md=f"{RES}/REPORT.md",
        figures=[f"{FIGURES}/{f}.png" for f in FIGURE_NAMES],
        code=code("analysis/report.py"),
    output:
        f"{RES}/REPORT.html",
    log:
        f"{LOGS}/report_html.log",
    params:
        title=f"Reproduction report: run {RUN}",
    resources:
        **ANALYSIS_RESOURCES,
    shell:
        "$SILO_PYTHON -m analysis.report --html {input.md} {output} --title '{params.title}' > {log} 2>&1"


rule export_vtu:
    input:
        snapshot=SNAPSHOT,
        code=code("analysis/vtu.py"),
    output:
        directory(VTU_DIR),
    params:
        contact_network=config["snapshot"]["contact_network"],
    log:
        f"{LOGS}/export_vtu/{RUN_DIR}.log",
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/export_vtu.py"


# A stretch of sample sets for ParaView (rule stretch_snapshots): the same export.
use rule export_vtu as export_stretch with:
    input:
        snapshot=f"{RES}/snapshots/{STRETCH}.h5",
        code=code("analysis/vtu.py"),
    output:
        directory(STRETCH_VTU_DIR),
    log:
        f"{LOGS}/export_vtu/{STRETCH}.log",
