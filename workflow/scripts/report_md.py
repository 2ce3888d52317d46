"""results/<run>/REPORT.md: setup, runs, cost of each stage (from the benchmark files), figures, claims."""
import os
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.stats import SEM_NOTE
from analysis.tables import read

cfg = snakemake.params.config
out = Path(snakemake.output[0])
sc = cfg["scene"]
smp = sc["sample"]
runs = read(snakemake.input.runs)
sets = read(snakemake.input.sets)


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def pm(v, s, digits=4):
    return f"{v:.{digits}g} ± {s:.2g}" if np.isfinite(s) else f"{v:.{digits}g}"


# -- setup ---------------------------------------------------------------------------------------
dt = float(sc["integration"]["dt"])
set_time = smp["frames"] * smp["frame_interval"] * dt
eq = sc["equilibrate"]
equilibrate = (f"fixed time {eq['time']:g}" if eq["criterion"] == "fixed_time" else
               f"steady flow: at least {eq['time']:g}, until {eq['windows']} windows of {eq['window']:g} agree "
               f"within {eq['tolerance']:g} (at most {eq['max_time']:g})")
cg = cfg["coarse_graining"]
versions = ", ".join(sorted(set(map(str, sets.get("solver_version", pd.Series(["?"])).dropna()))))
setup = table(["quantity", "value"], [
    ["silo W × t, aperture D", f"{sc['silo']['width']:g} × {sc['silo']['thickness']:g}, D = {sc['silo']['aperture']:g}"],
    ["grains (smooth / rough)", f"{cfg['systems']['smooth']['count']} / {cfg['systems']['rough']['count']}, "
                                f"d in [{sc['grains']['diameter_min']:g}, {sc['grains']['diameter_max']:g}]"],
    ["front/rear friction (smooth / rough)", f"{cfg['systems']['smooth']['front']:g} / {cfg['systems']['rough']['front']:g}"],
    ["obstacle", f"d_o = {sc['obstacle']['diameter']:g}, bumps {sc['obstacle']['bump_diameter']:g}, "
                 f"h_o measured to the {sc['obstacle']['h_o_reference'].replace('_', ' ')}"],
    ["h_o", ", ".join(f"{h:g}" for h in cfg["h_o"]) + " and no obstacle"],
    ["contact", f"k_n = {sc['contact']['k_n']:g}, gamma_n = {sc['contact']['gamma_n']:g}, "
                f"k_t = {sc['contact']['k_t']:.6g}, mu = {sc['contact']['mu']:g}; dt = {dt:g}"],
    ["recirculation", f"exit_y = {sc['recirculation']['exit_y']:g}, top_y = {sc['recirculation']['top_y']:g}"],
    ["fill", f"until kinetic energy per grain < {sc['fill']['kinetic_energy_per_grain']:g} (at most {sc['fill']['max_time']:g})"],
    ["equilibrate", equilibrate],
    ["sampling", f"{cfg['sampling']['sets']} sets × {smp['frames']} frames, every {smp['frame_interval']} steps "
                 f"= {set_time:g} time units per set"],
    ["coarse graining", f"{cg['kernel']} kernel, width w = {cg['width']:g}, bins every {cg['spacing']:g} "
                        f"over |x| <= {cg['x_range']:g} R"],
    ["error bars", SEM_NOTE],
    ["solver", versions or "?"],
])

# -- runs ----------------------------------------------------------------------------------------
run_rows = []
for r in runs.sort_values(["walls", "h_o"], na_position="first").itertuples():
    run_rows.append([r.walls, r.h_o_label, r.n_sets, pm(r.Q, r.Q_sem), pm(r.Q_profile, r.Q_profile_sem),
                     pm(r.Q_ratio, r.Q_ratio_sem, 3), pm(r.v_c, r.v_c_sem, 3), pm(r.phi_c, r.phi_c_sem, 3),
                     pm(r.Q_slope, r.Q_slope_sem, 2)])
runs_md = table(["walls", "h_o", "sets", "Q", "Q from profile", "Q/Q_n", "v_c", "phi_c", "Q drift per set"],
                run_rows)


# -- cost ----------------------------------------------------------------------------------------
def read_bench(path):
    b = pd.read_csv(path, sep="\t")
    return b.apply(pd.to_numeric, errors="coerce").iloc[-1]


stage_files = {k: [v] for k, v in snakemake.params.optional.items() if Path(v).exists()}
stage_files.update({stage: snakemake.input[f"bench_{stage}"] for stage in snakemake.params.stages})
cost_rows, total, starts, ends = [], 0.0, [], []
for stage, files in stage_files.items():
    b = pd.DataFrame([read_bench(p) for p in files])
    # a benchmark file is written when its job ends: its mtime minus the job's wall time is the start
    ends += [os.path.getmtime(p) for p in files]
    starts += [e - s for e, s in zip(ends[-len(files):], b["s"])]
    total += b["s"].sum()
    cost_rows.append([stage, len(b), f"{b['s'].sum():.1f}", f"{b['s'].max():.1f}",
                      f"{b['cpu_time'].sum():.1f}", f"{b['max_rss'].max():.0f}"])
cost_rows.append(["**all priced stages**", "", f"**{total:.1f}**", "", "", ""])
span = max(ends) - min(starts)
cost = table(["stage", "jobs", "wall s (sum)", "wall s (max job)", "CPU s (sum)", "max RSS MB"], cost_rows)

# -- figures -------------------------------------------------------------------------------------
figs = []
for png, caption in zip(snakemake.input.figures, snakemake.input.captions):
    name = Path(png).stem
    text = " ".join(Path(caption).read_text().split())
    rel = os.path.relpath(png, out.parent)
    figs.append(f"### {name.replace('fig', 'Fig. ')}\n\n![{name}]({rel})\n\n{text} "
                f"(also as [PDF]({rel[:-4]}.pdf))\n")

text = f"""# Reproduction report: run `{cfg['run']}`

Sharma & Bhateja, *Impact of an obstacle on granular flow through apertures* — DEM of a quasi-2D silo
with an obstacle above the outlet, smooth vs rough front/rear walls. Units: d, rho d^3, sqrt(d/g).
Every ± is the standard error of the mean over the {cfg['sampling']['sets']} sample sets of a run
(std with ddof = 1, divided by sqrt(n)); ratios carry first-order propagated errors.

## Setup

{setup}

## Runs

{runs_md}

"Q from profile" integrates the coarse-grained mass flux over the exit plane; it should agree with the
counted Q. "Q drift per set" is the least-squares slope of Q over the set index (steady runs: near 0).

## Cost of each stage

Wall and CPU seconds from the `benchmark:` files under `benchmarks/{cfg['run']}/`. Jobs run in parallel:
from the start of the first priced job to the end of the last, **{span:.0f} s ({span / 60:.1f} min)** elapsed
(including any pause between invocations of Snakemake).

{cost}

## Figures

{chr(10).join(figs)}
## Claims

{Path(snakemake.input.claims).read_text()}
Criteria: analysis/claims.py (n = {cfg['claims']['n_sigma']:g} combined standard errors; equality within
a relative tolerance of {cfg['claims']['tolerance']:g}, required to hold over the whole n-sigma interval).

## Files

- `tables/runs.csv`, `tables/profiles.csv`: per run means and standard errors; `tables/sets.csv`,
  `tables/profiles_sets.csv`: per sample set; `tables/claims.csv`: the table above.
- `figures/fig*.png|pdf`; `vtu/walls=*/h_o=*/run.pvd`: snapshot runs for ParaView.
- `scenes/`, `states/`, `frames/`: solver inputs and outputs; logs under `logs/{cfg['run']}/`.
"""
out.write_text(text)
