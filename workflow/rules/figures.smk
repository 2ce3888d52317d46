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
