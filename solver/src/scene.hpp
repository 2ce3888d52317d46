// The scene: what exists in the silo (grains, walls, obstacle, frictions) and how to run the stages.
// Parsed strictly from YAML (docs/scene.md): unknown or missing keys and out-of-range values are errors.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>

namespace silo {

// Bad input (scene, state, options): exit code 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Failure during a run (instability, I/O): exit code 1.
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct GrainSpec {
  long count = 0;
  double diameter_min = 0.9, diameter_max = 1.1;
  double density = 1.0;
  unsigned long long seed = 1;
};

struct SiloSpec {
  double width = 50, thickness = 1.2, aperture = 10;
};

struct Recirculation {
  double exit_y = -7, top_y = 400;
  double height() const { return top_y - exit_y; }
};

// Friction coefficient of each wall; 0 selects the normal-only path.
struct WallFriction {
  double front = 0, rear = 0, side = 0.4, base = 0.4;
};

enum class HoReference { lowest_point, centre };

// The obstacle's outline (obstacle.cpp lays the bumps on it): the paper's circle and the shapes of
// Endo, Reddy & Katsuragi (2017), all diameter wide across x before rotation.
enum class ObstacleShape { circle, triangle_up, triangle_down, bar };

struct ObstacleSpec {
  ObstacleShape shape = ObstacleShape::circle;
  double diameter = 10, h_o = 5;  // d_o: circle's diameter, triangle's side, bar's length
  double height = 0;              // the bar's (0 for the other shapes)
  double rotation = 0;            // degrees about z, counter-clockwise, about the centre
  HoReference reference = HoReference::lowest_point;
  double bump_diameter = 0.3;
  double mu = 0.4;
  // Height of the centre (circle: axis; triangle: centroid; bar: its centre) above the outlet plane;
  // for lowest_point, such that the bumps' envelope reaches down to h_o (obstacle.cpp: the outline's).
  double centre_y() const;
};

struct ContactSpec {
  double k_n = 1e6, gamma_n = 200, k_t = 2e6 / 7, gamma_t = 200, mu = 0.4;
};

struct IntegrationSpec {
  double dt = 1e-4;
  double min_steps_per_collision = 10;
  double skin = 0.2;
  double max_overlap = 0.05;
};

struct FillSpec {
  double kinetic_energy_per_grain = 1e-6;
  double max_time = 200;
};

enum class SteadyCriterion { steady_flow, fixed_time };

struct EquilibrateSpec {
  SteadyCriterion criterion = SteadyCriterion::steady_flow;
  double time = 20, window = 5;
  int windows = 3;
  double tolerance = 0.1, max_time = 200;
};

struct SampleSpec {
  long frames = 1000, frame_interval = 100, snapshot_every = 0;
  double exit_margin = 2.0, exit_half_height = 2.0;
};

struct Scene {
  std::string name;
  GrainSpec grains;
  SiloSpec silo;
  Recirculation recirculation;
  WallFriction walls;
  std::optional<ObstacleSpec> obstacle;
  ContactSpec contact;
  double gravity = 1.0;
  IntegrationSpec integration;
  FillSpec fill;
  EquilibrateSpec equilibrate;
  SampleSpec sample;
  double progress_seconds = 5;

  std::string text;    // the YAML it was parsed from (stored in every output)
  std::string source;  // file name, for error messages

  // Parse and validate; throws InputError naming the file and key.
  static Scene from_yaml(const std::string& yaml_text, const std::string& source);
  static Scene from_file(const std::string& path);

  // Collision time of the stiffest contact in the scene (the lightest effective mass: two smallest
  // grains, or a smallest grain against a wall or obstacle bump) and the restitution of a grain pair.
  double stiffest_collision_time() const;
  // Throws InputError if dt resolves the stiffest collision in fewer than min_steps_per_collision steps.
  void check_time_step() const;
  // Throws InputError naming the key (sample.frames, fill.max_time, equilibrate.*) if a set's or a
  // stage's steps overflow the step counter.
  void check_step_counts() const;
  // Throws InputError (grains.count) if the grains cannot settle below the top of the periodic box
  // even at random close packing.
  void check_capacity() const;
  double mean_grain_volume() const;
  static constexpr double random_close_packing = 0.64;

  // A description of the first physical difference that forbids continuing a state made with `other`
  // (empty if none). The obstacle is compared only if compare_obstacle.
  std::string physics_difference(const Scene& other, bool compare_obstacle) const;
};

double grain_mass(double diameter, double density);
// Collision time and restitution of the linear spring-dashpot with effective mass m_e, Eq. (1).
double collision_time(double k_n, double gamma_n, double m_e);
double restitution(double k_n, double gamma_n, double m_e);

}  // namespace silo
