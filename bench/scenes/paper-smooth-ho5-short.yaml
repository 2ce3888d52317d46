# The paper's smooth-wall silo with the obstacle at h_o = 5 d, cut to 2 400 grains (a shorter periodic box),
# for the small end of bench/scaling.sh.
name: paper-smooth-ho5-short
grains:
  count: 2400
  diameter_min: 0.9
  diameter_max: 1.1
  density: 1.0
  seed: 1
silo:
  width: 50
  thickness: 1.2
  aperture: 10
recirculation:
  exit_y: -7
  top_y: 60
surfaces:
  front:
    mu: 0.0
  rear:
    mu: 0.0
  left:
    mu: 0.4
  right:
    mu: 0.4
  base:
    mu: 0.4
obstacle:
  shape: circle
  diameter: 10
  h_o: 5
  h_o_reference: lowest_point
  bump_diameter: 0.3
  mu: 0.4
contact:
  k_n: 1.0e6
  gamma_n: 200
  k_t: 285714.2857142857
  gamma_t: 200
  mu: 0.4
gravity: 1.0
integration:
  dt: 1.0e-4
  min_steps_per_collision: 10
  skin: 0.2
  max_overlap: 0.05
fill:
  kinetic_energy_per_grain: 1.0e-5
  max_time: 200
equilibrate:
  criterion: fixed_time
  time: 10
  window: 5
  windows: 3
  tolerance: 0.1
  max_time: 200
sample:
  frames: 100
  frame_interval: 100
  snapshot_every: 0
  exit_region:
    margin: 2.0
    half_height: 2.0
output:
  progress_seconds: 5
