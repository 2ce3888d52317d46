# One rule and one script per figure: each figure is its own target, reads only the tidy tables it
# plots (Fig. 1 its snapshot), and a change of its script redoes it alone (a change of the shared
# style, all of them).

FIGURE_INPUTS = {
    "fig1": {"snapshot": SNAPSHOT.format(walls=SNAPSHOT_RUNS[0][0], h_o=SNAPSHOT_RUNS[0][1])},
    "fig2": {"runs": f"{TABLES}/runs.csv"},
    "fig3": {"profiles": f"{TABLES}/profiles.csv"},
    "fig4": {"profiles": f"{TABLES}/profiles.csv"},
    "fig5": {"runs": f"{TABLES}/runs.csv"},
}

for _fig, _inputs in FIGURE_INPUTS.items():

    rule:
        name:
            f"figure_{_fig}"
        input:
            **_inputs,
            code=code(f"workflow/scripts/{_fig}.py", "analysis/plotstyle.py"),
        output:
            png=report(f"{FIGURES}/{_fig}.png", caption=f"../report/{_fig}.rst", category="Figures"),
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


# Steadiness, seen (docs/statistics.md): every run's outflow counter from the outlet's opening through
# the equilibration and all sample sets, Q in windows and the start-up transient (MSER), one panel per
# run, one figure per run, and the table; its own rule, since it reads the states and sets, not a table.
rule steadiness:
    input:
        equilibrated=per_run(EQUIL_STATE),
        sets=[SET_FRAMES.format(walls=w, h_o=h, k=k) for w, h in RUNS for k in SETS],   # run by run
        script=code("workflow/scripts/steadiness.py")[0],
        code=code("analysis/steadiness.py", "analysis/h5md.py", "analysis/plotstyle.py"),
    output:
        png=report(f"{FIGURES}/steadiness.png", caption="../report/steadiness.rst", category="Figures"),
        pdf=f"{FIGURES}/steadiness.pdf",
        csv=f"{TABLES}/steadiness.csv",
        per_run=per_run(f"{FIGURES}/steadiness/{{walls}}_h_o={{h_o}}.png"),
    log:
        f"{LOGS}/steadiness.log",
    benchmark:
        f"{BENCH}/steadiness.tsv"
    params:
        runs=[list(r) for r in RUNS],
        sets=len(SETS),
        n_sigma=config["claims"]["n_sigma"],
        dpi=config["figures"]["dpi"],
        systems=config["systems"],
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/logged.py"
