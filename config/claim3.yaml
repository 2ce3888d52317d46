# Claim 3 settled (issue 17, item 3): the smooth-wall deficit 1 - Q/Q_n at the paper's highest
# placement (h_o = 25 d), which the default run finds at 17 % against the paper's "nearly 10 %", from
# independent fills, and whether Q comes back to Q_n higher up (h_o = 30, 35, 40 d). Smooth walls only:
# the claims that need the rough walls are not played here. The LAMMPS route runs the same h_o = 25 d
# scene and its no-obstacle reference at full size (validation: below), from the same equilibrated
# states as our solver, so that the deficit is seen by both engines.
#
#   snakemake -c2 --configfile config/claim3.yaml         (results/claim3/, published: docs/studies/claim3/)
#
# Sized by the default run's power analysis (docs/reproduction/tables/power_claims.csv): claim 3's
# deciding test (3b: 1 - Q/Q_n within 0.05..0.15, estimate 0.173 +- 0.0077 over 2 fills, 1 dof) resolves
# with probability 0.8 at 8 fills in the default's family of 47 tests (Holm level down to 0.001); in this
# study's own family of 6 tests (report.claim3_study, analysis/claim3_study.py: level >= 0.05/6) 6 fills
# suffice (t(1 - 0.05/6, 5) = 3.53: 0.173 - 0.15 = 0.023 > (3.53 + 0.92) x 0.0077 x sqrt(2/6) = 0.020). One
# set per fill: the error bars are over the fills (sd of the fill means / sqrt(6)); the fill-to-fill share
# is not estimable with one.
#
# Measured: `/usr/bin/time -v snakemake -c2 --configfile config/claim3.yaml` in a fresh clone, 64 min 41 s,
# 6 862 CPU s (docs/studies/claim3/REPORT.md). It finds the deficit at 25 d at 16.4 +- 3.1 % (not resolved:
# the no-obstacle flow's set-to-set scatter, which the default's two fills underestimated) and Q 14.5-15.2 %
# below Q_n at 30-40 d.
#
# Cost, at the default run's measured rates (docs/performance.md: fill ~310 CPU s, equilibration ~115,
# a set of 4 time units ~48): 6 fills x (310 + 5 runs x (115 + 48)) ~ 6 800 CPU s, plus the LAMMPS route
# (our fill, 2 equilibrations, 2 x 3 sets in each engine) ~ 1 500 CPU s: ~2.3 CPU h, ~70 min on 2 cores.
run: claim3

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

h_o: [25, 30, 35, 40]      # the paper's highest placement and three above it; no obstacle: always run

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
  sets: 6             # sample sets per run, one on each of ...
  fills: 6            # ... 6 independent fills; error bars over the fills

snapshot:             # short side runs with full snapshots: Fig. 1 (first entry) and the VTU export
  frames: 20
  frame_interval: 200
  contact_network: true   # the VTU export's force chains (contacts_<i>.vtu)
  runs:
    - {system: smooth, h_o: 25}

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
  validation: true     # the LAMMPS route: validation: below
  accuracy_cost: false
  claim3_study: true   # the deficit at every placement, decided in its own family (docs/statistics.md)
  publish: docs/studies/claim3

# The LAMMPS route at full size: the same scenes (count_fraction 1, the main top_y), 3 sets each engine
# from one equilibrated state per run (docs/lammps.md)
validation:
  count_fraction: 1.0
  top_y: 400
  runs: [[smooth, none], [smooth, 25]]
  sets: 3
  frames: 80
  lammps_ranks: 2
