# The paper's full protocol: its silo, grain counts and placements, and its statistics:
# 10 sets x 10 000 frames per run, for h_o = 5, 10, 15, 20, 25 and no obstacle, both wall types (12 runs).
#
# Frame interval (the paper gives none): 200 steps = 0.02 time units. A grain leaves at v ~ 2-3 sqrt(gd),
# so it crosses the w = d coarse-graining box in ~0.4 time units and is seen in ~20 frames: the Heaviside
# average is then a smooth time average, not a lottery of which grains straddle the box edge at the
# sampling instants. Each set covers 10 000 x 0.02 = 200 time units, ~ 40 exit transit times D / v, so the
# ten set means are independent samples for the error bars.
#
# Cost model: a set is 10 000 x 200 = 2e6 steps of ~18 700 grains, a run 10 sets plus equilibration
# (at most max_time 200 = 2e6 steps) on each of its 2 fills, so 12 runs x 2 equilibrations + 4 fills
# (each at most 2e6 steps) are at most ~2.9e8 steps ~ 5.4e12 grain-steps, one core per run. The time this takes is in the README (stated
# there once). Frames: ~100 MB per set, ~ 12 GB for the 120 sets.
run: paper

solver:
  threads: 1          # --threads per solver job: independent runs in parallel use 2 cores better
  build_type: Release
  build_jobs: 2       # cmake --build -j

systems:              # the two wall types of the paper (front/rear wall friction) and their grain counts;
  # further systems, labels and scene overrides: config/config.yaml, docs/pipeline.md
  smooth: {count: 18860, front: 0.0, rear: 0.0}
  rough: {count: 18560, front: 0.4, rear: 0.4}

h_o: [5, 10, 15, 20, 25]   # the paper: 5 d to 25 d, plus the no-obstacle reference

scene:                # everything of docs/scene.md except name, grains.count, surfaces.front/rear.mu, obstacle.h_o
  grains: {diameter_min: 0.9, diameter_max: 1.1, density: 1.0, seed: 1}
  silo: {width: 50, thickness: 1.2, aperture: 10}
  recirculation: {exit_y: -7, top_y: 400}
  surfaces: {left: {mu: 0.4}, right: {mu: 0.4}, base: {mu: 0.4}}   # front/rear mu: systems.<system>
  obstacle: {shape: circle, diameter: 10, h_o_reference: lowest_point, bump_diameter: 0.3, mu: 0.4}
  contact: {k_n: 1.0e+6, gamma_n: 200, k_t: 285714.2857142857, gamma_t: 200, mu: 0.4}
  gravity: 1.0
  # the paper's dt and k_n; the default run's accuracy-cost study (docs/performance.md "What accuracy costs") finds
  # that dt = 2e-4 or k_n = 1e5 bias Q by ~6 %, and that a 150 d fill gives the same exit within 4-5 %
  integration: {dt: 1.0e-4, min_steps_per_collision: 10, skin: 0.2, max_overlap: 0.05}
  fill: {kinetic_energy_per_grain: 1.0e-6, max_time: 200}
  # until steady: at least 20 time units, then the flow rate over the last 3 windows of 10 time units
  # agrees within 5 %
  equilibrate: {criterion: steady_flow, time: 20, window: 10, windows: 3, tolerance: 0.05, max_time: 200}
  sample:
    frames: 10000         # per set, as the paper
    frame_interval: 200   # steps between frames (0.02 time units; see the top of this file)
    snapshot_every: 0     # the sets carry no full snapshots; the snapshot rule makes them
    exit_region: {margin: 2.0, half_height: 2.0}
  output: {progress_seconds: 10}

sampling:
  sets: 10            # sample sets per run, as the paper, ...
  fills: 2            # ... from 2 independent fills of 5 consecutive sets; error bars over the fills

snapshot:             # short side runs with full snapshots: Fig. 1 (first entry) and the VTU export
  frames: 20
  frame_interval: 200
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

# REPORT.md's sections beyond figures and claims; each adds its own simulations (their cost, measured
# for the default config: docs/performance.md, "Measured costs")
report:
  validation: true    # the same scenes in LAMMPS (docs/lammps.md), a reduced silo
  # six variants of a paper-length reference would be six more runs as long as a paper run: this config
  # cites the default config's study instead (docs/performance.md, "What accuracy costs")
  accuracy_cost: false
