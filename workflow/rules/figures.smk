# One rule and one script per figure of the registry (workflow/report/figures.yaml): each figure is its
# own target, reads only what its entry names (the tidy tables it plots, Fig. 1 its snapshot), and a
# change of its script redoes it alone (a change of the shared style, all of them).

# What a figure can read, by the names of the registry's `reads:`
FIGURE_SOURCES = {"snapshot": SNAPSHOT.format(system=SNAPSHOT_RUNS[0][0], h_o=SNAPSHOT_RUNS[0][1]),
                  **{t: f"{TABLES}/{t}.csv" for t in PUBLISHED_TABLES if t != "costs"}}
refusing(figures.check_reads, FIGURE_REGISTRY, FIGURE_SOURCES)

for _fig, _entry in FIGURE_REGISTRY.items():

    rule:
        name:
            f"figure_{_fig}"
        input:
            **{name: FIGURE_SOURCES[name] for name in _entry.reads},
            code=code(_entry.script, "analysis/plotstyle.py", *_entry.modules),
        output:
            png=report(f"{FIGURES}/{_fig}.png", caption=f"../../{_entry.caption}", category="Figures"),
            pdf=f"{FIGURES}/{_fig}.pdf",
        log:
            f"{LOGS}/figures/{_fig}.log",
        benchmark:
            BENCHMARK["figure"].format(fig=_fig)
        params:
            dpi=config["figures"]["dpi"],
            options=config["figures"].get(_fig, {}),  # this figure's own settings only
        resources:
            **ANALYSIS_RESOURCES,
        script:
            "../scripts/figure.py"


# Steadiness, seen (docs/statistics.md): every chain's outflow counter (a run on one fill) from the
# outlet's opening through the equilibration and its sample sets, Q in windows and the start-up
# transient (MSER), one panel per chain, one figure per chain, and the table; its own rule, since it
# reads the states and sets, not a table.
rule steadiness:
    input:
        equilibrated=per_run_fill(EQUIL_STATE),   # run by run, fill by fill
        sets=[SET_FRAMES.format(system=w, h_o=h, k=k) for w, h in RUNS for k in SETS],   # run by run
        script=code("workflow/scripts/steadiness.py")[0],
        code=code("analysis/steadiness.py", "analysis/h5md.py", "analysis/plotstyle.py"),
    output:
        png=report(f"{FIGURES}/steadiness.png", caption="../report/steadiness.rst", category="Figures"),
        pdf=f"{FIGURES}/steadiness.pdf",
        csv=f"{TABLES}/steadiness.csv",
        per_run=per_run_fill(f"{FIGURES}/steadiness/{{system}}_h_o={{h_o}}_fill={{fill}}.png"),
    log:
        f"{LOGS}/steadiness.log",
    benchmark:
        f"{BENCH}/steadiness.tsv"
    params:
        runs=[list(r) for r in RUNS],
        sets=len(SETS),
        fills=len(FILLS),
        n_sigma=config["claims"]["n_sigma"],
        dpi=config["figures"]["dpi"],
        systems=config["systems"],
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/logged.py"
