// The scene: what exists in the silo (grains, walls, obstacle, frictions) and how to run the stages.
// Parsed strictly from YAML (docs/scene.md): unknown or missing keys and out-of-range values are errors.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/errors.hpp"
#include "geometry/obstacle.hpp"
#include "geometry/surface.hpp"
#include "law/laws.hpp"

namespace silo {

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

// A surface a grain touches (surface.hpp gives its geometry) with its own law: the grains' law with
// the surface's overrides (at least mu; mu = 0 selects the normal-only path).
struct SurfaceSpec {
  std::string name;
  LawSpec law;
  SurfaceMotion motion;  // surfaces.<name>.motion (the base only): still unless given
};
// The silo's surfaces, in the order their forces are summed: the front wall z = 0, the rear wall
// z = thickness, the left and right walls x = -+width/2, the base y = 0 with the aperture.
inline constexpr const char* surface_names[] = {"front", "rear", "left", "right", "base"};
inline constexpr int surface_count = sizeof(surface_names) / sizeof(surface_names[0]);

struct IntegrationSpec {
  double dt = 1e-4;
  double min_steps_per_collision = 10;
  double skin = 0.2;
  double max_overlap = 0.05;
};

struct FillSpec {
  double kinetic_energy_per_grain = 1e-6;
  double max_time = 200;
  // At rest also when the energy has stopped falling (over plateau_time) with the translation at rest:
  // translational energy per grain below kinetic_energy_per_grain, no grain faster than this (optional).
  double max_grain_speed = 0.1;
  static constexpr double plateau_time = 5;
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
  std::vector<SurfaceSpec> surfaces;  // surface_names' order
  std::optional<ObstacleSpec> obstacle;
  LawSpec contact;  // the grain-grain law (contact:)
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

  const SurfaceSpec& surface(const std::string& name) const;
  // Every kind of contact the scene has, with its law and its head-on impact for grains of diameter
  // d: grain-grain (m_e = m/2, R_e = d/4), grain-<surface> (m_e = m, R_e = d/2) and grain-obstacle
  // (m_e = m, the bump fixed; R_e of the grain and a bump).
  struct Interaction {
    std::string between;
    const LawSpec* law;
    Impact impact;
  };
  std::vector<Interaction> interactions(double d) const;
  // The stiffest of them for the smallest grains: the shortest collision time (the law's own).
  struct Collision {
    std::string between;
    double t_c;
  };
  Collision stiffest_collision() const;
  double stiffest_collision_time() const { return stiffest_collision().t_c; }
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

// The silo's surfaces (surface_names), built from its width, thickness and aperture: the one
// description of the walls that the passes, the watchdog and the tests use.
std::vector<Surface> silo_surfaces(const Scene& scene);

}  // namespace silo
