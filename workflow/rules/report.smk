# Claims table, REPORT.md (the page a person reads first), REPORT.html (the same page with its
# figures inside, for a browser, offline) and the VTU export of the snapshot runs.

localrules: report_html

rule claims:
    input:
        runs=f"{TABLES}/runs.csv",
        profiles=f"{TABLES}/profiles.csv",
        code=code("analysis/claims.py", "analysis/stats.py"),
    output:
        csv=report(f"{TABLES}/claims.csv", caption="../report/claims.rst", category="Claims"),
        tests=f"{TABLES}/claims_tests.csv",
        md=f"{TABLES}/claims.md",
    log:
        f"{LOGS}/claims.log",
    params:
        claims={k: v for k, v in config["claims"].items() if k != "roles"},   # the thresholds
        roles=CLAIM_ROLES,          # role -> the system that plays it (None: none does)
        systems=config["systems"],
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/claims.py"


rule report_md:
    input:
        unpack(lambda wildcards: {f"bench_{k}": v for k, v in stage_benchmarks().items()}),
        unpack(report_sections),
        script=code("workflow/scripts/report_md.py")[0],
        runs=f"{TABLES}/runs.csv",
        sets=f"{TABLES}/sets.csv",
        claims=f"{TABLES}/claims.md",
        figures=[f"{FIGURES}/{f}.png" for f in FIGURE_NAMES],
        captions=code(*(f"workflow/report/{f}.rst" for f in FIGURE_NAMES)),
    output:
        f"{RES}/REPORT.md",
    log:
        f"{LOGS}/report_md.log",
    params:
        config=config,
        stages=list(stage_benchmarks()),
        validation=VAL_CFG,
        accuracy=ACC_CFG,
        roles=CLAIM_ROLES,
        optional={"build_solver": BENCHMARK["build_solver"]},
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/logged.py"


# REPORT.md as one HTML file with its figures embedded (pandoc, Debian's package: `--self-contained`
# in Debian 12's pandoc 2.17, `--embed-resources --standalone` from 2.19 on): it works offline, moved
# anywhere. `snakemake --report` makes Snakemake's own report, which downloads its scripts.
rule report_html:
    input:
        unpack(report_sections),
        md=f"{RES}/REPORT.md",
        figures=[f"{FIGURES}/{f}.png" for f in FIGURE_NAMES],
    output:
        f"{RES}/REPORT.html",
    log:
        f"{LOGS}/report_html.log",
    params:
        title=f"Reproduction report: run {RUN}",
        # pandoc's page is a 36em column of 20px text: wider here, for the tables
        style="<style>body { max-width: 60em; font-size: 16px } table { border-collapse: collapse }"
        " th, td { border-bottom: 1px solid #ccc; padding: 0.1em 0.6em }</style>",
    resources:
        **ANALYSIS_RESOURCES,
    shell:
        "(command -v pandoc > /dev/null || {{ echo 'pandoc is missing: bash .ci/install-deps.sh' >&2; exit 1; }}; "
        "if pandoc --help | grep -q -- --embed-resources; then embed='--embed-resources --standalone';"
        " else embed=--self-contained; fi; "
        "pandoc --from=markdown --to=html5 $embed --resource-path=$(dirname {input.md})"
        " --metadata pagetitle='{params.title}' --variable header-includes='{params.style}'"
        " --output={output} {input.md}) > {log} 2>&1"


rule export_vtu:
    input:
        snapshot=SNAPSHOT,
        code=code("analysis/vtu.py"),
    output:
        directory(VTU_DIR),
    log:
        f"{LOGS}/export_vtu/{RUN_DIR}.log",
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/export_vtu.py"
