# What accuracy costs at the paper's scale (issue 17, item 5): the accuracy-cost decision (cheapest
# settings for a target error on Q and v_c; docs/performance.md "What accuracy costs") on the paper's silo,
# not the CI silos. A reduced design that fits one session on 2 cores: the smooth walls alone, the
# reference run at h_o = 5 d (the schema's default reference) with its no-obstacle run, 10 sets of one
# fill, one chain like each variant's; the simulated knobs one value each (dt 2e-4, k_n 1e5 with dt scaled, 70 % of the
# grains), the analysis knobs as the schema (frames, frame interval, w). Sized by the time at hand, not
# by a power analysis of its own: the deviations it can see are those beyond its error bars.
#
#   snakemake -c2 --configfile config/accuracy.yaml      (results/accuracy/, published: docs/studies/accuracy/)
#
# Measured: `/usr/bin/time -v snakemake -c2 --configfile config/accuracy.yaml` in a fresh clone, 36 min 7 s,
# 3 273 CPU s (docs/studies/accuracy/REPORT.md, docs/performance.md "At the paper's scale").
#
# Cost, at the default run's measured rates (fill ~310 CPU s, equilibration ~115, a set ~48): the main
# DAG 1 fill + 2 equilibrations + 20 sets ~ 1 500 CPU s; the variants one chain each (a fill, an
# equilibration, 10 sets) at 0.5 (dt), ~0.3 (k_n) and 0.7 (fill) of the reference chain's ~910 CPU s,
# ~1 400: ~0.8 CPU h, ~25 min on 2 cores.
run: accuracy

solver:
  threads: 1          # --threads per solver job: independent runs in parallel use 2 cores better
  build_type: Release
  build_jobs: 2       # cmake --build -j

# The simulated systems by name (stored in paths as walls=<name>), in the order of the figures: grain
# count and front/rear wall friction, an optional `label` (figures, report) and `scene:` overrides of
# this system alone (deep-merged over `scene:` below). The paper's two wall types; a third, e.g.
#   mu02: {count: 18700, front: 0.2, rear: 0.2, label: "walls at mu = 0.2"}
# runs every h_o too. The claims compare the systems of `claims.roles` (default: smooth and rough).
systems:
  smooth: {count: 18860, front: 0.0, rear: 0.0}

h_o: [5]                   # the accuracy-cost reference's placement; no obstacle: always run

scene:                # everything of docs/scene.md except name, grains.count, surfaces.front/rear.mu, obstacle.h_o
  grains: {diameter_min: 0.9, diameter_max: 1.1, density: 1.0, seed: 1}
  silo: {width: 50, thickness: 1.2, aperture: 10}
  recirculation: {exit_y: -7, top_y: 400}
  surfaces: {left: {mu: 0.4}, right: {mu: 0.4}, base: {mu: 0.4}}   # front/rear mu: systems.<system>
  obstacle: {shape: circle, diameter: 10, h_o_reference: lowest_point, bump_diameter: 0.3, mu: 0.4}
  contact: {k_n: 1.0e+6, gamma_n: 200, k_t: 285714.2857142857, gamma_t: 200, mu: 0.4}
  gravity: 1.0
  # dt and k_n as the paper: a coarser step (2e-4) or softer grains (k_n = 1e5, dt scaled) raised Q by ~6 %
  # on a short design; on the paper's silo +0.3 +- 2.5 and +1.7 +- 2.0 %, bounds that still rule them out
  # for 3 % on Q (docs/performance.md "What accuracy costs", docs/studies/accuracy/)
  integration: {dt: 1.0e-4, min_steps_per_collision: 10, skin: 0.2, max_overlap: 0.05}
  fill: {kinetic_energy_per_grain: 1.0e-5, max_time: 200}
  # fixed time: a predictable cost; 10 time units cover the exit transient and one fall of the
  # re-entering grains from top_y onto the free surface (~40 d: ~9 time units)
  equilibrate: {criterion: fixed_time, time: 10, window: 5, windows: 3, tolerance: 0.1, max_time: 200}
  sample:
    # frames per set (paper: 10 000): fewer frames only widen the error bars; the accuracy-cost study
    # finds no bias from halving them, nor from a coarser frame interval or w = 2 d
    frames: 80
    frame_interval: 500   # steps between frames: 0.05 time units, so a set covers 4 time units
    snapshot_every: 0     # the sets carry no full snapshots; the snapshot rule makes them
    exit_region: {margin: 2.0, half_height: 2.0}
  output: {progress_seconds: 10}

sampling:
  sets: 10            # sample sets per run, as the paper, from one fill: one chain, as each variant
  fills: 1

snapshot:             # short side runs with full snapshots: Fig. 1 (first entry) and the VTU export
  frames: 20
  frame_interval: 200
  contact_network: true   # the VTU export's force chains (contacts_<i>.vtu)
  runs:
    - {system: smooth, h_o: 5}

coarse_graining:
  kernel: heaviside   # heaviside (the paper's) | gaussian
  width: 1.0          # w in d (paper: w = d); gaussian: sigma = w / 2
  spacing: 1.0        # distance between bin centres; one bin is centred on x = 0
  x_range: 1.0        # bins with |x| <= x_range * R, R = D / 2
  gaussian_cutoff: 3.0  # gaussian: truncated at this many sigma

figures:
  dpi: 200
  fig1: {y_max: 60}   # the front view shows exit_y <= y <= y_max

claims:               # thresholds of analysis/claims.py
  n_sigma: 2.0        # steadiness and accuracy-cost bands (n standard errors); no longer decides a claim
  alpha: 0.05         # family-wise error of all the claims' verdicts (Holm, Student-t intervals)
  tolerance: 0.05     # "equal" = the relative difference (or profile distance D) lies within this
  smooth_deficit: 0.10            # claim 3: "about 10 % below" ...
  smooth_deficit_tolerance: 0.05  # ... within this (absolute, on 1 - Q/Q_n)
  unchanged_above: 10             # claim 6: profiles unchanged for h_o above this
  power: 0.8                      # power analysis: sets long enough to resolve with this probability

# REPORT.md's sections beyond figures and claims
report:
  validation: false
  accuracy_cost: true
  publish: docs/studies/accuracy

accuracy_cost:
  reference: {system: smooth, h_o: 5}
  dt: [2.0e-4]
  k_n: [1.0e+5]
  fill: [0.7]
  frames: [0.1, 0.25, 0.5]
  interval: [2, 5]
  w: [0.5, 2.0]
  targets: [0.10, 0.03, 0.01]
