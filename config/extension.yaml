# The budgeted extension at the paper's scale (issue 17, item 2): the default design (config/config.yaml,
# whose run it reuses as round 0) and after it rounds of more fills for the runs of the claims still open,
# within a CPU budget (claims.extend below; docs/statistics.md "A budgeted extension"). With rounds >= 1 the
# base design's claims are decided at alpha / 2, so its verdicts may be fewer than the default's.
#
#   snakemake -c2 --configfile config/extension.yaml --config replace=true
#        (after the default run, in the same clone: results/default/ again, published: docs/studies/extension/)
#
# Sized before the run, from the published default's tables (docs/reproduction/tables; analysis/extension.py
# plan()): at the next round's level claims 1 and 4 need 4 fills per system, claims 5 and 7 need 6 and 7,
# claims 3, 2 and 6 need 10, 104 and 106. Their deciding tests read both systems, so a round extends all 12 runs: one
# more fill a round is priced 1.37 CPU h, two 2.73. The budget is what one session on 2 cores has left
# after the default: first 1.5 CPU h, for round 1 alone (one fill more for every run; round 2 then finds
# the budget short and decides the same sets again at its smaller level). The run of 2026-12-24 priced
# that round at 1.59 CPU h (its default ran 16 % slower than the published one, on the same code) and
# extended nothing; the budget was then raised to 2.0, still one round, before any fill was added. The
# levels of the rounds (rounds: 2) did not change, so neither did the error control. The full extension
# (rounds 3, 2 fills a round, 12 CPU h: README, "Beyond the default run") is for a longer session or a cluster.
#
# Measured: `/usr/bin/time -v snakemake -c2 --configfile config/extension.yaml --config replace=true` after the
# default in the same clone: 51 min 19 s, 5 380 CPU s; round 1 priced 1.59, measured 1.48 CPU h
# (docs/studies/extension/REPORT.md, "A budgeted extension").
#
run: default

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
  rough: {count: 18560, front: 0.4, rear: 0.4}

h_o: [5, 10, 15, 20, 25]   # obstacle placements, as the paper; the no-obstacle reference is always run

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
    # frames per set: the default's (config/config.yaml), so that its run is round 0. The published study
    # (docs/studies/extension/) ran on the default of 2026-12-24 with 80 frames, before the default's were 60
    frames: 60
    frame_interval: 500   # steps between frames: 0.05 time units, so a set covers 3 time units
    snapshot_every: 0     # the sets carry no full snapshots; the snapshot rule makes them
    exit_region: {margin: 2.0, half_height: 2.0}
  output: {progress_seconds: 10}

sampling:
  sets: 10            # sample sets per run, as the paper ...
  fills: 2            # ... from 2 independent fills of 5 consecutive sets each; error bars over the fills

snapshot:             # short side runs with full snapshots: Fig. 1 (first entry) and the VTU export
  frames: 20
  frame_interval: 200
  contact_network: true   # the VTU export's force chains (contacts_<i>.vtu)
  runs:
    - {system: smooth, h_o: 10}
    - {system: rough, h_o: 10}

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
  extend: {rounds: 2, fills_per_round: 1, budget_cpu_hours: 2.0}   # sized in this file's header

# REPORT.md's sections beyond figures and claims; each adds its own simulations (the measured time of
# the run with them is in the README)
report:
  validation: false   # the same scenes in LAMMPS (docs/lammps.md), a reduced silo
  accuracy_cost: false # variants of the reference run (docs/performance.md, "What accuracy costs")
  publish: docs/studies/extension  # REPORT.md, figures (PNG) and tables (CSV) copied here: the published study
