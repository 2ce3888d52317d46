"""results/<run>/figures/steadiness.png|pdf, figures/steadiness/<walls>_h_o=<h>.png and
tables/steadiness.csv: each run's outflow record from the opening through every sample set, its flow
rate in windows and its start-up transient (analysis/steadiness.py; docs/statistics.md, "Steadiness").
Inputs: the runs' equilibrated states and their sample sets, run by run, in params.runs' order."""
from pathlib import Path

from analysis import plotstyle
from analysis import steadiness as st

runs = [tuple(r) for r in snakemake.params.runs]
n_sets = int(snakemake.params.sets)
states, frames = list(snakemake.input.equilibrated), list(snakemake.input.sets)
if len(states) != len(runs) or len(frames) != len(runs) * n_sets:
    raise SystemExit(f"steadiness: {len(states)} states and {len(frames)} sets for {len(runs)} runs x {n_sets} sets")
n_sigma = float(snakemake.params.n_sigma)
systems = snakemake.params.systems
results = [st.analyse_run(w, h, states[i], frames[i * n_sets:(i + 1) * n_sets], n_sigma)
           for i, (w, h) in enumerate(runs)]

tab = st.table(results)
tab.to_csv(snakemake.output.csv, index=False)
print(tab.to_string())
for r in tab.itertuples():
    if not r.transient_ended_before_sets:
        print(f"warning: walls={r.walls} h_o={r.h_o_label}: the transient ({r.transient_time:.3g}) outlasts the "
              f"equilibration ({r.equilibration_time:.3g}): {r.set_windows_cut} sampled windows "
              f"{r.cut_shift_sigma:+.1f} sigma off the rest")
    if r.transient_at_search_limit:
        print(f"warning: walls={r.walls} h_o={r.h_o_label}: MSER's truncation ({r.transient_windows} windows) is its "
              f"search limit, the first half of the {r.windows} windows: the transient lasted at least "
              f"{r.transient_time:.3g}, its end is not resolved")
    if r.window_fallback:
        print(f"warning: walls={r.walls} h_o={r.h_o_label}: window fallback: {r.window_fallback}")

dpi = snakemake.params.dpi
plotstyle.save(st.overview_figure(results, systems, n_sigma), [snakemake.output.png, snakemake.output.pdf], dpi)
for r, path in zip(results, snakemake.output.per_run):
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    plotstyle.save(st.run_figure(r, systems), [path], dpi)
