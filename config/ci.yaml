# CI run: tiny silos through the whole DAG (fill, equilibrate, 10 sets, figures, claims, report, VTU)
# once the solver is built; the measured time is in the README. Physics as the paper's except the size:
# W = 20, D = d_o = 6, 400 grains (a ~20 d fill), two placements and no obstacle. The numbers are
# too noisy to decide the claims; the run checks that every stage works.
run: ci

solver: {threads: 1, build_type: Release, build_jobs: 2}

systems:
  smooth: {count: 400, front: 0.0, rear: 0.0}
  rough: {count: 400, front: 0.4, rear: 0.4}

h_o: [3, 6]

scene:
  grains: {diameter_min: 0.9, diameter_max: 1.1, density: 1.0, seed: 1}
  silo: {width: 20, thickness: 1.2, aperture: 6}
  # the loose fill lattice (~1.1 d spacing, 18 per row) needs ~25 d; re-entering grains fall from 32
  recirculation: {exit_y: -7, top_y: 32}
  surfaces: {left: {mu: 0.4}, right: {mu: 0.4}, base: {mu: 0.4}}   # front/rear mu: systems.<system>
  obstacle: {shape: circle, diameter: 6, h_o_reference: lowest_point, bump_diameter: 0.3, mu: 0.4}
  contact: {k_n: 1.0e+6, gamma_n: 200, k_t: 285714.2857142857, gamma_t: 200, mu: 0.4}
  gravity: 1.0
  integration: {dt: 1.0e-4, min_steps_per_collision: 10, skin: 0.2, max_overlap: 0.05}
  fill: {kinetic_energy_per_grain: 1.0e-4, max_time: 40}
  equilibrate: {criterion: fixed_time, time: 3, window: 1, windows: 3, tolerance: 0.2, max_time: 20}
  sample:
    frames: 50
    frame_interval: 200   # 1 time unit per set
    snapshot_every: 0
    exit_region: {margin: 2.0, half_height: 2.0}
  output: {progress_seconds: 5}

sampling: {sets: 10, fills: 2}   # 2 fills of 5 sets: the two-level statistics run, too noisy to decide

snapshot:
  frames: 3
  frame_interval: 200
  contact_network: true   # the VTU export's force chains (contacts_<i>.vtu)
  runs:
    - {system: smooth, h_o: 3}

# bins at |x| <= 2: the edge bins of x_range 1 (|x| = 3) are often empty in a set this short
coarse_graining: {kernel: heaviside, width: 1.0, spacing: 1.0, x_range: 0.7, gaussian_cutoff: 3.0}

figures:
  dpi: 100
  fig1: {y_max: 25}

claims:
  n_sigma: 2.0        # steadiness and accuracy-cost bands (n standard errors); no longer decides a claim
  alpha: 0.05         # family-wise error of all the claims' verdicts (Holm, Student-t intervals)
  calibration_trials: 400   # tables/calibration.csv in seconds (the default's 4000: a smaller Monte Carlo error)
  tolerance: 0.05
  smooth_deficit: 0.10
  smooth_deficit_tolerance: 0.05
  unchanged_above: 3
  power: 0.8

report: {validation: true, accuracy_cost: true, publish: results/ci/published}

# Both engines on the CI silo itself (LAMMPS where `lmp` is installed), three short sets each.
validation:
  count_fraction: 1.0
  top_y: 32
  runs: [[smooth, none], [rough, 3]]
  sets: 3
  frames: 25
  frame_interval: 200
  nsigma: 2.0

# One value per knob: the DAG, not the numbers (too short to resolve a bias).
accuracy_cost:
  reference: {system: smooth, h_o: 3}
  dt: [2.0e-4]
  k_n: [1.0e+5]
  fill: [0.7]
  frames: [0.5]
  interval: [2]
  w: [2.0]
  targets: [0.10, 0.03, 0.01]   # the decision: the cheapest settings for each total uncertainty on Q, v_c
