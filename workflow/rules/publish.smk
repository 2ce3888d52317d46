# The reproduction, published: REPORT.md, the figures as PNG and the tables as CSV of this run (the list:
# published() in common.smk), copied into the folder of `report.publish` (the default config:
# docs/reproduction/, committed with the repository) in results/<run>/'s layout, so that the report's
# links work there. Frames, states, PDFs and the VTU export stay in results/.

rule publish:
    input:
        unpack(lambda wildcards: published_inputs()),
    output:
        [f"{PUBLISH_DIR}/{rel}" for rel in published()] if PUBLISH_DIR else [],
    log:
        f"{LOGS}/publish.log",
    benchmark:
        f"{BENCH}/publish.tsv"
    params:
        sources=list(published().values()),   # in the order of the outputs
        note=f"Published copy of `results/{RUN}/REPORT.md` (rule publish, workflow/rules/publish.smk): the "
        "figures as PNG and the tables as CSV; the PDFs, frames, states and VTU export stay in results/.",
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/publish.py"
