# Sized to resolve every claim the default run leaves open: the default config (config/config.yaml, the
# paper's design) with sets 87.5 times longer, from the default run's power analysis as published when the
# default's sets were 4 time units (docs/statistics.md, "Power analysis"; docs/reproduction/ has been remade
# since with sets of 3 and the fills' two-level errors, under which longer sets no longer resolve these
# claims: README, "Beyond the default run"): at 4 time units a set,
# claims 2, 5 and 7 were not resolved, and for each of their deciding tests to resolve with probability
# 0.8 they need k = 3.3, 86.7 and 32.2 times longer sets; claim 5's (the rough no-obstacle v_y profile
# against its mirror image: D = 0.059 +- 0.029 on a tolerance of 0.05) sets the length: 350 time units
# (7000 frames x 500 steps; the paper's own sets are 200 time units). Claims 1, 3, 4 and 6 are already
# decided at the default's length.
#
# Estimated cost, from the default run's measured CPU seconds per time unit (power_claims.csv, claim 5):
# ~187 CPU hours, i.e. ~4 days on the 2-core machine, or ~16 h on a cluster running the 12 runs in
# parallel (each run: 10 x 350 time units = 3.5e7 steps of ~18 700 grains, one core):
#   snakemake --profile workflow/profiles/slurm --configfile=config/claims.yaml \
#             --default-resources slurm_account=ACCOUNT slurm_partition=PARTITION
# Frames: ~25 MB per set (the default run wrote 280 kB for 80 frames), ~3 GB for the 120 sets.
run: claims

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
    # frames per set (paper: 10 000): fewer frames only widen the error bars; the accuracy-cost study
    # finds no bias from halving them, nor from a coarser frame interval or w = 2 d
    frames: 7000
    frame_interval: 500   # steps between frames: 0.05 time units, so a set covers 350 time units
    snapshot_every: 0     # the sets carry no full snapshots; the snapshot rule makes them
    exit_region: {margin: 2.0, half_height: 2.0}
  output: {progress_seconds: 10}

# Sized before the two-level statistics (docs/statistics.md, "Two levels"): with the error bars over the
# fills, longer sets no longer shrink the fill-to-fill part nor add degrees of freedom, and the power
# analysis now prices more fills instead (tables/power_claims.csv, fills_needed): resize from there.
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

# REPORT.md's sections beyond figures and claims; each adds its own simulations (the measured time of
# the run with them is in the README)
report:
  validation: false   # the same scenes in LAMMPS (docs/lammps.md), a reduced silo
  accuracy_cost: false # variants of the reference run (docs/performance.md, "What accuracy costs")
