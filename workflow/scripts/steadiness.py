"""results/<run>/figures/steadiness.png|pdf, figures/steadiness/<walls>_h_o=<h>_fill=<f>.png and
tables/steadiness.csv: each chain's (a run on one fill) outflow record from the opening through its
sample sets, its flow rate in windows and its start-up transient (analysis/steadiness.py;
docs/statistics.md, "Steadiness"). Inputs: the equilibrated states run by run and fill by fill, and the
sample sets run by run, in params.runs' order (set k of a run on fill k // m: analysis/sampling.py)."""
from pathlib import Path

from analysis import plotstyle
from analysis import steadiness as st
from analysis.sampling import sets_per_fill

runs = [tuple(r) for r in snakemake.params.runs]
n_sets, n_fills = int(snakemake.params.sets), int(snakemake.params.fills)
m = sets_per_fill(n_sets, n_fills)
states, frames = list(snakemake.input.equilibrated), list(snakemake.input.sets)
if len(states) != len(runs) * n_fills or len(frames) != len(runs) * n_sets:
    raise SystemExit(f"steadiness: {len(states)} states and {len(frames)} sets for {len(runs)} runs x {n_fills} "
                     f"fills x {m} sets")
n_sigma = float(snakemake.params.n_sigma)
systems = snakemake.params.systems
results = [st.analyse_run(w, h, states[i * n_fills + f], frames[i * n_sets + f * m:i * n_sets + (f + 1) * m],
                          n_sigma, fill=f)
           for i, (w, h) in enumerate(runs) for f in range(n_fills)]

tab = st.table(results)
tab.to_csv(snakemake.output.csv, index=False)
print(tab.to_string())
for r in tab.itertuples():
    if not r.transient_ended_before_sets:
        print(f"warning: walls={r.walls} h_o={r.h_o_label} fill={r.fill}: the transient ({r.transient_time:.3g}) outlasts the "
              f"equilibration ({r.equilibration_time:.3g}): {r.set_windows_cut} sampled windows "
              f"{r.cut_shift_sigma:+.1f} sigma off the rest")
    if r.transient_at_search_limit:
        print(f"warning: walls={r.walls} h_o={r.h_o_label} fill={r.fill}: MSER's truncation ({r.transient_windows} windows) is its "
              f"search limit, the first half of the {r.windows} windows: the transient lasted at least "
              f"{r.transient_time:.3g}, its end is not resolved")
    if r.window_fallback:
        print(f"warning: walls={r.walls} h_o={r.h_o_label} fill={r.fill}: window fallback: {r.window_fallback}")

dpi = snakemake.params.dpi
plotstyle.save(st.overview_figure(results, systems, n_sigma), [snakemake.output.png, snakemake.output.pdf], dpi)
for r, path in zip(results, snakemake.output.per_run):
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    plotstyle.save(st.run_figure(r, systems, n_fills), [path], dpi)
