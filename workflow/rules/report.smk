# Claims table, REPORT.md (the page a person reads first) and the VTU export of the snapshot runs.

rule claims:
    input:
        runs=f"{TABLES}/runs.csv",
        profiles=f"{TABLES}/profiles.csv",
        code=code("analysis/claims.py", "analysis/stats.py"),
    output:
        csv=report(f"{TABLES}/claims.csv", caption="../report/claims.rst", category="Claims"),
        md=f"{TABLES}/claims.md",
    log:
        f"{LOGS}/claims.log",
    params:
        claims=config["claims"],
    script:
        "../scripts/claims.py"


def report_sections(wildcards):
    """The optional sections of REPORT.md (config `report:`): their tables and figure."""
    files = {}
    if config["report"]["validation"]:
        files["validation"] = f"{RES}/validation/lammps.csv"
    if config["report"]["accuracy_cost"]:
        files["accuracy_csv"] = f"{RES}/accuracy-cost/accuracy-cost.csv"
        files["accuracy_png"] = f"{RES}/accuracy-cost/accuracy-cost.png"
    return files


rule report_md:
    input:
        unpack(lambda wildcards: {f"bench_{k}": v for k, v in stage_benchmarks().items()}),
        unpack(report_sections),
        runs=f"{TABLES}/runs.csv",
        sets=f"{TABLES}/sets.csv",
        claims=f"{TABLES}/claims.md",
        figures=[f"{FIGURES}/{f}.png" for f in FIGURE_NAMES],
        captions=code(*(f"workflow/report/{f}.rst" for f in FIGURE_NAMES)),
    output:
        f"{RES}/REPORT.md",
    params:
        config=config,
        stages=list(stage_benchmarks()),
        validation=lambda wildcards: VAL_CFG,  # validation.smk is included after this file
        accuracy=lambda wildcards: ACC_CFG,
        optional={"build_solver": BENCHMARK["build_solver"]},
    script:
        "../scripts/report_md.py"


rule export_vtu:
    input:
        snapshot=SNAPSHOT,
        code=code("analysis/vtu.py"),
    output:
        directory(VTU_DIR),
    log:
        f"{LOGS}/export_vtu/{RUN_DIR}.log",
    script:
        "../scripts/export_vtu.py"
