"""Snakemake script of rule accuracy_cost (workflow/rules/accuracy.smk): error against CPU time, one CSV
and one figure (analysis/accuracy_cost.py)."""
import matplotlib

matplotlib.use("Agg")
from analysis.accuracy_cost import plot_accuracy_cost, table  # noqa: E402

sm = snakemake  # noqa: F821


def variant_paths(knob, value):
    """A variant's sets, fill and equilibrate benchmarks and states, and per-set benchmarks (accuracy.smk)."""
    d, st = f"{sm.params.acc}/frames/knob={knob}/value={value}", f"{sm.params.acc}/states/knob={knob}/value={value}"
    bench = [f"{sm.params.bench}/{stage}/knob={knob}/value={value}.tsv" for stage in ("fill", "equilibrate")]
    return ([f"{d}/set={k}.h5" for k in sm.params.sets], *bench, f"{st}/fill.h5", f"{st}/equilibrate.h5",
            [f"{sm.params.bench}/sample/knob={knob}/value={value}/set={k}.tsv" for k in sm.params.sets])


with open(sm.log[0], "w") as log:
    df, ref_cpu = table(sm.input.ref_sets, sm.input.ref_states, sm.input.ref_bench, sm.params.variants, variant_paths,
                        sm.params.cfg, sm.params.cg, sm.params.threads, log)
    df.to_csv(sm.output.csv, index=False)
    print(df.to_string(), file=log)
plot_accuracy_cost(df, ref_cpu, sm.params.cfg["reference"], [sm.output.png, sm.output.pdf], sm.params.dpi,
                   systems=(sm.config.get("systems") or {}))
